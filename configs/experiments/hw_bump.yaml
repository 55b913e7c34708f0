# The disturbance scenario (configs/scenarios/bump.yaml): on the hardware profile, a knock of 1.5 mm
# along the finger pads and 5 degrees after the run's 35th action (the 15th MPC step after 20
# initial actions); both variants, every shipped object, square and spiral. A 1.5 mm knock is
# less than gamma = 2 mm, so by itself it need not trigger an update: the second condition
# lowers gamma to 1 mm to exercise the recovery by adapting actions.
name: hw_bump
description: a bump in the middle of a trace on the hardware profile; recovery of both variants
out: runs/hw_bump
n_jobs: 2
config: configs/scenarios/bump.yaml
conditions:
  gamma2: {}
  gamma1: {algorithm: {loop: {gamma: 1.0}}}
grid:
  condition: [gamma2, gamma1]
  variant: [default, paper]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [square, spiral]
  initial: [20]
  sigma: [0.1]
  repeats: 1
