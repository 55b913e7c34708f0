# The controllers side by side at the issue's size (issue 11): the default (MPC over the GP
# models, learning online), the default with online learning off (as it was before), and the two
# baselines a user could pick instead -- broyden (uncalibrated visual servoing with a
# Broyden-updated Jacobian) and jacobian (a windowed affine model) -- each with both variants'
# exploration, on the ideal and the hardware profiles; 12 initial actions, 5 objects x 4
# trajectories x 5 seeds = 100 traces a row (1600 cells). peers.yaml holds the same controllers
# and the default's learning switches on a grid of 10 traces a row.
# Two grids: the product profile x controller, and the default's MPC with online learning off on
# both profiles (online learning applies to the MPC only: docs/controllers.md).
name: peers_full
description: controllers side by side, ideal and hardware profiles, 100 traces a row
out: runs/peers_full
n_jobs: 2
conditions:
  offline: {algorithm: {learning: {online: false}}}
grid:
  - variant: [default, paper]
    object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
    trajectory: [triangle, square, pi, spiral]
    initial: [12]
    repeats: 5
    axes:
      sim.profile: [hardware, ideal]
      algorithm.controller.kind: [mpc, broyden, jacobian]
  - condition: [offline]
    variant: [default, paper]
    object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
    trajectory: [triangle, square, pi, spiral]
    initial: [12]
    repeats: 5
    axes:
      sim.profile: [hardware, ideal]
