# On the hardware profile of the simulated hand (configs/profiles/hardware.yaml, docs/sim.md).
# The paper's Sec. VI-C (Fig. 10): the MPC optimization scale sigma = 0.02 .. 0.3 on the orange
# cube, 4 trajectories x 5 repeats; 20 initial actions; both variants (120 traces each).
name: hw_exp2_sigma
description: adapting actions vs the MPC optimization scale sigma
out: runs/hw_exp2
n_jobs: 2
config: configs/profiles/hardware.yaml
grid:
  variant: [default, paper]
  object: [orange_cube]
  trajectory: [triangle, square, pi, spiral]
  initial: [20]
  sigma: [0.02, 0.03, 0.05, 0.1, 0.2, 0.3]
  repeats: 5
