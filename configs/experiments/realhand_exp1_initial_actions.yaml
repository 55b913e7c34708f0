# On the calibrated simulated hand (configs/profiles/realhand.yaml, docs/sim.md, "Calibration").
# The paper's Sec. VI-B (Fig. 9), reduced to what ran in the time of issue 22: 10, 20, 30 initial
# exploratory actions x 5 objects x 4 trajectories x 1 repeat, sigma = 0.1, both variants (60
# traces a variant). The full grid is configs/experiments/hw_exp1_initial_actions.yaml with this
# config (15 and 25 initial actions as well, 5 repeats).
name: realhand_exp1_initial_actions
description: manipulation error and adapting actions vs the number of initial exploratory actions, calibrated hand
out: runs/realhand_exp1
n_jobs: 2
config: configs/profiles/realhand.yaml
grid:
  variant: [default, paper]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [triangle, square, pi, spiral]
  initial: [10, 20, 30]
  sigma: [0.1]
  repeats: 1
