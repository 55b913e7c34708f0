# The controllers side by side on generated held-out tasks (issue 23) on the calibrated simulated
# hand: configs/profiles/realhand.yaml (issue 22) for every cell (the experiment's config:), under
# the rule of peers_gen.yaml: the default variant's exploration and budget, controller.step_limit
# 2.0 and the actuators' headroom for every controller, the trace anchored where the hand is
# (loop.anchor: trace; segment 1 reported apart). Each controller's settings were chosen by the
# same procedure as for the hardware profile, on the calibrated profile's own tuning tasks (seeds
# 1000+): `scripts/tune_controllers.py --step-limit 2 --config configs/profiles/realhand.yaml`
# chose broyden lookahead 1, jacobian lookahead 1, pf_jacobian pf_noise 0.3 / pf_degrade_mm 0.5,
# the MPC its shipped settings (docs/results.md). The tasks: seeds 0..19 (objects) and 0..2 / 0..1
# (trajectories), 100 traces a row, none seen by the tuning.
# rh-mpc-scale: the default with mpc.scale_to_limit (as hw-mpc-scale in peers_gen.yaml).
name: peers_gen_realhand
description: controllers side by side on 100 generated held-out traces, one rule for all, calibrated hand
out: runs/peers_gen_realhand
n_jobs: 2
config: configs/profiles/realhand.yaml
conditions:
  rh-mpc: {algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0}}}
  rh-mpc-scale: {algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0}, mpc: {scale_to_limit: true}}}
  rh-broyden: {algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0, kind: broyden, lookahead: 1}}}
  rh-jacobian: {algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0, kind: jacobian, lookahead: 1}}}
  rh-pf_jacobian: {algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0, kind: pf_jacobian, pf_noise: 0.3, pf_degrade_mm: 0.5}}}
grid:
  condition: [rh-mpc, rh-mpc-scale, rh-broyden, rh-jacobian, rh-pf_jacobian]
  variant: [default]
  object: [gen:convex:0, gen:convex:1, gen:convex:2, gen:convex:3, gen:convex:4, gen:convex:5, gen:convex:6, gen:convex:7, gen:convex:8, gen:convex:9, gen:convex:10, gen:convex:11, gen:convex:12, gen:convex:13, gen:convex:14, gen:convex:15, gen:convex:16, gen:convex:17, gen:convex:18, gen:convex:19]
  trajectory: [gen:polygon:0, gen:polygon:1, gen:polygon:2, gen:curve:0, gen:curve:1]
  initial: [12]
  sigma: [0.1]
  repeats: 1
