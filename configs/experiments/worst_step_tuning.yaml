# Issue 23, the worst single step (goal <= 2 mm): the default with and without mpc.scale_to_limit
# (a rollout control beyond controller.step_limit scaled back onto it along its own direction
# inside the planner, instead of the loop clipping each actuator, which turns the control), on
# TUNING tasks only -- generated objects and trajectories with seeds 1000 and up, sim seed 1000 --
# under the comparison's rule (step limit 2.0 = exploration.l, the trace anchored where the hand
# is), on the hardware profile (worst_step_tuning_realhand.yaml: the calibrated one). Chosen on these cells: the candidate with the lower worst single step,
# provided it finishes as many traces and its mean error is no higher; then measured on the
# comparison's cells (peers_gen.yaml, peers_gen_realhand.yaml and their budgets).
name: worst_step_tuning
description: the default with and without mpc.scale_to_limit on tuning tasks (seeds 1000+), hardware profile
out: runs/worst_step_tuning
n_jobs: 2
conditions:
  hw-mpc: {sim: {profile: hardware}, algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0}}}
  hw-mpc-scale: {sim: {profile: hardware}, algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0}, mpc: {scale_to_limit: true}}}
grid:
  condition: [hw-mpc, hw-mpc-scale]
  variant: [default]
  object: [gen:convex:1000, gen:convex:1001, gen:convex:1002, gen:convex:1003, gen:convex:1004, gen:convex:1005, gen:convex:1006, gen:convex:1007, gen:convex:1008, gen:convex:1009]
  trajectory: [gen:polygon:1000, gen:polygon:1001, gen:curve:1000, gen:curve:1001]
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 1000
