# The disturbance scenario (configs/scenarios/bump.yaml): on the hardware profile, a knock of 1.5 mm
# along the finger pads and 5 degrees after the run's 50th action (about the 30th MPC step after
# 20 initial actions); both variants, every shipped object and trajectory.
name: hw_bump
description: a bump in the middle of a trace on the hardware profile; recovery of both variants
out: runs/hw_bump
n_jobs: 2
config: configs/scenarios/bump.yaml
grid:
  variant: [default, paper]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [square, spiral]
  initial: [20]
  sigma: [0.1]
  repeats: 1
