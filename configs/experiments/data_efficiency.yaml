# Data efficiency on the hardware profile (issue 11, must-show 2): error and completion against the
# number of initial exploratory actions, for every controller. The goal: the default at 6 initial
# actions (Grace et al. needed 5.4 exploratory iterations) beats the paper variant at 20.
# 5 objects x the square x 1 seed per point (the issue's 4 trajectories x 5 seeds would take about
# 8 hours of this 2-core machine).
name: data_efficiency
description: error and completion vs initial exploratory actions per controller, hardware profile
out: runs/data_efficiency
n_jobs: 2
variants:
  broyden:  {base: default, algorithm: {controller: {kind: broyden}}}
  jacobian: {base: default, algorithm: {controller: {kind: jacobian}}}
conditions:
  hw: {sim: {profile: hardware}}
grid:
  condition: [hw]
  variant: [default, paper, broyden, jacobian]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [square]
  initial: [4, 6, 8, 12, 20]
  sigma: [0.1]
  repeats: 1
