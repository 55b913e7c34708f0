# On the hardware profile of the simulated hand (configs/profiles/hardware.yaml, docs/sim.md).
# The paper's Sec. VI-B (Fig. 9): 10, 15, 20, 25, 30 initial exploratory actions x 5 objects
# x 4 trajectories, sigma = 0.1; both variants. One repeat (100 traces a variant), not the
# paper's 5: a paper-variant cell takes about a minute on the hardware profile (its MPC stalls
# until the step budget), 5 repeats would take about 8 hours of this 2-core machine.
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
  repeats: 1
