# On the hardware profile of the simulated hand (configs/profiles/hardware.yaml, docs/sim.md).
# The paper's Sec. VI-D (Fig. 11): models self-identified on the orange cube with 25 initial
# actions, used on each of the 5 objects with no initial exploratory actions, 4 repeats per
# trajectory; beside them the orange cube traced with its own 25 initial actions. Both variants.
name: hw_exp3_transfer
description: model transfer from the orange cube (25 actions) to every object, with no initial exploration
out: runs/hw_exp3
n_jobs: 2
config: configs/profiles/hardware.yaml
grid:                          # the source object traced with its own exploration (green in Fig. 11)
  variant: [default, paper]
  object: [orange_cube]
  trajectory: [triangle, square, pi, spiral]
  initial: [25]
  sigma: [0.1]
  repeats: 4
transfer:                      # the same models transferred to each object (blue in Fig. 11)
  variant: [default, paper]
  source_object: orange_cube
  source_initial: 25
  objects: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [triangle, square, pi, spiral]
  sigma: [0.1]
  repeats: 4
