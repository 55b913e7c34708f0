# Stop on a point against tracing a path (README, "Stop on a point: waypoints mode"): each cell a
# new session that explores 20 actions and traces the 10 points of trajectories/points10.yaml,
# in waypoints mode (the MPC holds each point until the measured POM stays within
# algorithm.waypoints.tolerance_mm for hold_steps steps) or as a path (each point reached within
# alpha, then the next); 5 objects x 3 seeds on both profiles. A cell of each mode with the same
# object, seed and profile explores alike, so both modes start from the same model.
# `selfid report runs/waypoints --out runs/waypoints/report` gives waypoints.md: final errors,
# success rates and steps per point, per profile and mode.
name: waypoints
description: waypoints mode against path mode, the 10 points of points10, ideal and hardware profiles
out: runs/waypoints
n_jobs: 2
grid:
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [points10]
  initial: [20]
  mode: [waypoints, path]
  repeats: 3
  axes:
    sim.profile: [ideal, hardware]
