# The controllers side by side on generated held-out tasks (issue 23), under one rule for all:
# the hardware profile; the default variant's exploration and budget; one bound on a step's
# control -- the actuators' headroom and controller.step_limit 2.0 (= exploration.l, the range the
# exploration covered) -- for every controller; each trace anchored where the hand is after
# exploration (loop.anchor: trace; segment 1 is still reported apart). Each controller's settings
# were chosen by scripts/tune_controllers.py --step-limit 2 (one procedure: 4 candidates each,
# most finished then lowest mean error, on generated tasks with seeds 1000+); the tasks here have
# seeds 0..19 (objects) and 0..2 / 0..1 (trajectories): 20 objects x 5 trajectories = 100 traces
# a row, none seen by the tuning. hw-mpc-scale: the default with mpc.scale_to_limit (the step
# limit met inside the planner, along each control's direction; chosen on tuning seeds by
# worst_step_tuning.yaml): the comparison's rule for the default since 2026-12-18, hw-mpc beside
# it. The calibrated hand: peers_gen_realhand.yaml. peers_gen_budget.yaml: the default and
# pf_jacobian at 5 and 6 initial actions.
name: peers_gen
description: controllers side by side on 100 generated held-out traces, one rule for all, hardware profile
out: runs/peers_gen
n_jobs: 2
conditions:
  hw-mpc: {sim: {profile: hardware}, algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0}}}
  hw-mpc-scale: {sim: {profile: hardware}, algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0}, mpc: {scale_to_limit: true}}}
  hw-broyden: {sim: {profile: hardware}, algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0, kind: broyden, lookahead: 2}}}
  hw-jacobian: {sim: {profile: hardware}, algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0, kind: jacobian, lookahead: 1}}}
  hw-pf_jacobian: {sim: {profile: hardware}, algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0, kind: pf_jacobian, pf_noise: 0.3, pf_degrade_mm: 1.0}}}
grid:
  condition: [hw-mpc, hw-mpc-scale, hw-broyden, hw-jacobian, hw-pf_jacobian]
  variant: [default]
  object: [gen:convex:0, gen:convex:1, gen:convex:2, gen:convex:3, gen:convex:4, gen:convex:5, gen:convex:6, gen:convex:7, gen:convex:8, gen:convex:9, gen:convex:10, gen:convex:11, gen:convex:12, gen:convex:13, gen:convex:14, gen:convex:15, gen:convex:16, gen:convex:17, gen:convex:18, gen:convex:19]
  trajectory: [gen:polygon:0, gen:polygon:1, gen:polygon:2, gen:curve:0, gen:curve:1]
  initial: [12]
  sigma: [0.1]
  repeats: 1
