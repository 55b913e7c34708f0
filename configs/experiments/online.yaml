# Online learning on the ideal profile (issue 11): does conditioning the models on the executed MPC
# steps cost anything where the models were already good? (It is the default variant's since this
# measurement.) The default variant with and without `learning.online`, on the variants sweep's grid (20 initial actions, 5 objects x 4 trajectories x
# 3 seeds = 60 traces a condition); the goal for making it the default: mean error within 5 % of
# the default's and every trace finished.
name: online
description: the default variant with and without online learning, ideal profile, 20 initial actions
out: runs/online
n_jobs: 2
conditions:
  offline: {algorithm: {learning: {online: false}}}
  online: {algorithm: {learning: {online: true}}}
grid:
  condition: [offline, online]
  variant: [default]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [triangle, square, pi, spiral]
  initial: [20]
  sigma: [0.1]
  repeats: 3
