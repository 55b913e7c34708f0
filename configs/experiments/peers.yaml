# The controllers side by side (issue 11): the default (MPC over the GP models), the paper variant,
# and the two baselines a user could pick instead -- broyden (uncalibrated visual servoing with a
# Broyden-updated Jacobian, Jagersand et al. 1996-97) and jacobian (a windowed affine model, the
# shape of Grace et al.'s ICRA 2024 inverse-Jacobian method without its particle filter) -- each
# on the variants' own exploration; then the default's learning switches one at a time (ablation).
# 12 initial actions, both profiles, 5 objects x 2 trajectories x 1 seed: the issue's grid
# (4 trajectories x 5 seeds) would take about 10 hours of this 2-core machine.
name: peers
description: controllers and the default's learning switches, ideal and hardware profiles
out: runs/peers
n_jobs: 2
# Online learning is the default's since these were measured; `hw` and `ideal` below are the
# default as it is now (online), `hw-offline` the default before it (docs/controllers.md).
conditions:
  ideal: {}
  hw-offline: {sim: {profile: hardware}, algorithm: {learning: {online: false}}}
  ideal-broyden: {algorithm: {controller: {kind: broyden}}}
  ideal-jacobian: {algorithm: {controller: {kind: jacobian}}}
  hw: {sim: {profile: hardware}}
  hw-broyden: {sim: {profile: hardware}, algorithm: {controller: {kind: broyden}}}
  hw-jacobian: {sim: {profile: hardware}, algorithm: {controller: {kind: jacobian}}}
  hw-online-forget: {sim: {profile: hardware}, algorithm: {learning: {online: true, forget: true}}}
  hw-uncertainty: {sim: {profile: hardware}, algorithm: {mpc: {uncertainty_weight: 1.0}, learning: {online: false}}}
  ideal-online-forget: {algorithm: {learning: {online: true, forget: true}}}
  ideal-uncertainty: {algorithm: {mpc: {uncertainty_weight: 1.0}, learning: {online: false}}}
  ideal-offline: {algorithm: {learning: {online: false}}}
grid:
  condition: [hw, hw-offline, hw-broyden, hw-jacobian, ideal, ideal-broyden, ideal-jacobian, hw-online-forget, hw-uncertainty,
              ideal-offline, ideal-online-forget, ideal-uncertainty]
  variant: [default, paper]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [square, spiral]
  initial: [12]
  sigma: [0.1]
  repeats: 1
