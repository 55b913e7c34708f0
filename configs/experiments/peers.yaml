# The controllers side by side (issue 11): the default (MPC over the GP models), the paper variant,
# and the two baselines a user could pick instead -- broyden (uncalibrated visual servoing with a
# Broyden-updated Jacobian, Jagersand et al. 1996-97) and jacobian (a windowed affine model, the
# shape of Grace et al.'s ICRA 2024 inverse-Jacobian method without its particle filter) -- each
# on the variants' own exploration; then the default's learning switches one at a time (ablation).
# 12 initial actions, both profiles, 5 objects x 2 trajectories x 1 seed: the issue's grid
# (4 trajectories x 5 seeds) is peers_full.yaml.
# Two grids: the product profile x controller, and the MPC's learning switches on both profiles
# (online learning is the default's since these were measured; `offline` is the default before
# it, docs/controllers.md).
name: peers
description: controllers and the default's learning switches, ideal and hardware profiles
out: runs/peers
n_jobs: 2
conditions:
  offline: {algorithm: {learning: {online: false}}}
  online-forget: {algorithm: {learning: {online: true, forget: true}}}
  uncertainty: {algorithm: {mpc: {uncertainty_weight: 1.0}, learning: {online: false}}}
grid:
  - variant: [default, paper]
    object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
    trajectory: [square, spiral]
    initial: [12]
    axes:
      sim.profile: [hardware, ideal]
      algorithm.controller.kind: [mpc, broyden, jacobian]
  - condition: [offline, online-forget, uncertainty]
    variant: [default, paper]
    object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
    trajectory: [square, spiral]
    initial: [12]
    axes:
      sim.profile: [hardware, ideal]
