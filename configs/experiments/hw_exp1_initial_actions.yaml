# On the hardware profile of the simulated hand (configs/profiles/hardware.yaml, docs/sim.md).
# The paper's Sec. VI-B (Fig. 9): 10, 15, 20, 25, 30 initial exploratory actions x 5 objects
# x 4 trajectories x 5 repeats, sigma = 0.1; both variants (500 traces a variant; about 15
# minutes on a 2-core machine since a step ends as on the hand, effect 7 of docs/sim.md).
name: hw_exp1_initial_actions
description: manipulation error and adapting actions vs the number of initial exploratory actions
out: runs/hw_exp1
n_jobs: 2
config: configs/profiles/hardware.yaml
grid:
  variant: [default, paper]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [triangle, square, pi, spiral]
  initial: [10, 15, 20, 25, 30]
  sigma: [0.1]
  repeats: 5
