# explore_design.yaml's generated held-out tasks on the calibrated real-hand profile
# (configs/profiles/realhand.yaml): the default variant, exploratory design random vs tour,
# 12 initial actions, sigma 0.1, 20 objects x 5 trajectories = 100 traces a design.
name: explore_design_realhand
description: exploratory design random vs tour, default variant, calibrated real-hand profile, generated tasks
out: runs/explore_design_realhand
n_jobs: 2
config: configs/profiles/realhand.yaml
grid:
  variant: [default]
  object: [gen:convex:0, gen:convex:1, gen:convex:2, gen:convex:3, gen:convex:4, gen:convex:5, gen:convex:6, gen:convex:7, gen:convex:8, gen:convex:9, gen:convex:10, gen:convex:11, gen:convex:12, gen:convex:13, gen:convex:14, gen:convex:15, gen:convex:16, gen:convex:17, gen:convex:18, gen:convex:19]
  trajectory: [gen:polygon:0, gen:polygon:1, gen:polygon:2, gen:curve:0, gen:curve:1]
  initial: [12]
  sigma: [0.1]
  repeats: 1
  axes:
    algorithm.exploration.design: [random, tour]
