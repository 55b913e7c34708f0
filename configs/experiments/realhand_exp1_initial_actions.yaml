# On the calibrated simulated hand (configs/profiles/realhand.yaml, docs/sim.md, "Calibration").
# The paper's Sec. VI-B (Fig. 9) as the paper ran it: 10, 15, 20, 25, 30 initial exploratory
# actions x 5 objects x 4 trajectories x 5 repeats, sigma = 0.1, both variants (500 traces a
# variant, 1000 cells; docs/results.md, "On the calibrated profile").
name: realhand_exp1_initial_actions
description: manipulation error and adapting actions vs the number of initial exploratory actions, calibrated hand
out: runs/realhand_exp1
n_jobs: 2
config: configs/profiles/realhand.yaml
grid:
  variant: [default, paper]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [triangle, square, pi, spiral]
  initial: [10, 15, 20, 25, 30]
  sigma: [0.1]
  repeats: 5
