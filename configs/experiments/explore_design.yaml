# Does exploration that moves the object trace better? (issue 22, brief B item 4.) The default
# variant with its exploratory design the default's (`random`: mirrored pairs) or `tour` (the
# same kind of mirrored pairs in sets played in order of direction, docs/sim.md, "Exploration
# that moves the object"), 12 initial actions, sigma 0.1:
#  * the hardware profile on generated held-out tasks, as peers_gen.yaml draws them: 20 objects
#    (gen:convex:0-19) x 5 trajectories (gen:polygon:0-2, gen:curve:0-1) = 100 traces a design;
#  * the ideal profile on the shipped shapes: 5 objects x 4 trajectories = 20 traces a design.
# The calibrated real-hand profile on the same generated tasks: explore_design_realhand.yaml.
name: explore_design
description: exploratory design random vs tour, default variant, hardware (generated tasks) and ideal (shipped shapes)
out: runs/explore_design
n_jobs: 2
grid:
  - variant: [default]
    object: [gen:convex:0, gen:convex:1, gen:convex:2, gen:convex:3, gen:convex:4, gen:convex:5, gen:convex:6, gen:convex:7, gen:convex:8, gen:convex:9, gen:convex:10, gen:convex:11, gen:convex:12, gen:convex:13, gen:convex:14, gen:convex:15, gen:convex:16, gen:convex:17, gen:convex:18, gen:convex:19]
    trajectory: [gen:polygon:0, gen:polygon:1, gen:polygon:2, gen:curve:0, gen:curve:1]
    initial: [12]
    sigma: [0.1]
    repeats: 1
    axes:
      sim.profile: [hardware]
      algorithm.exploration.design: [random, tour]
  - variant: [default]
    object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
    trajectory: [triangle, square, pi, spiral]
    initial: [12]
    sigma: [0.1]
    repeats: 1
    axes:
      sim.profile: [ideal]
      algorithm.exploration.design: [random, tour]
