# Each effect of the hardware profile, measured: the hardware profile with one effect switched off
# (no-X, leave-one-out) and the ideal hand with only that effect (only-X, add-one; effect 7,
# step_end, included), beside the full profile and the ideal hand; both variants, 20 initial
# actions, 5 objects x 4 trajectories x 3 seeds = 60 traces a row, as the issue asked (1680 cells,
# 48 minutes on a 2-core machine: the paper variant's stalled cells are most of it; `repeats: 1`,
# 20 traces a row, takes about 10 minutes).
name: hw_effects
description: contribution of each effect of the hardware profile, leave-one-out and add-one
out: runs/hw_effects
n_jobs: 2
conditions:
  ideal: {}
  hardware: {sim: {profile: hardware}}
  no-camera: {sim: {profile: hardware, effects: {camera: {enabled: false}}}}
  no-calibration: {sim: {profile: hardware, effects: {calibration: {enabled: false}}}}
  no-servo: {sim: {profile: hardware, effects: {servo: {enabled: false}}}}
  no-friction: {sim: {profile: hardware, effects: {friction: {enabled: false}}}}
  no-regrasp: {sim: {profile: hardware, effects: {regrasp: {enabled: false}}}}
  no-step_end: {sim: {profile: hardware, effects: {step_end: {enabled: false}}}}
  only-camera: {sim: {profile: hardware, effects: {calibration: {enabled: false}, servo: {enabled: false}, friction: {enabled: false}, regrasp: {enabled: false}, step_end: {enabled: false}}}}
  only-calibration: {sim: {profile: hardware, effects: {camera: {enabled: false}, servo: {enabled: false}, friction: {enabled: false}, regrasp: {enabled: false}, step_end: {enabled: false}}}}
  only-servo: {sim: {profile: hardware, effects: {camera: {enabled: false}, calibration: {enabled: false}, friction: {enabled: false}, regrasp: {enabled: false}, step_end: {enabled: false}}}}
  only-friction: {sim: {profile: hardware, effects: {camera: {enabled: false}, calibration: {enabled: false}, servo: {enabled: false}, regrasp: {enabled: false}, step_end: {enabled: false}}}}
  only-regrasp: {sim: {profile: hardware, effects: {camera: {enabled: false}, calibration: {enabled: false}, servo: {enabled: false}, friction: {enabled: false}, step_end: {enabled: false}}}}
  only-step_end: {sim: {profile: hardware, effects: {camera: {enabled: false}, calibration: {enabled: false}, servo: {enabled: false}, friction: {enabled: false}, regrasp: {enabled: false}}}}
grid:
  condition: [ideal, hardware, no-camera, no-calibration, no-servo, no-friction, no-regrasp, no-step_end, only-camera, only-calibration, only-servo, only-friction, only-regrasp, only-step_end]
  variant: [default, paper]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [triangle, square, pi, spiral]
  initial: [20]
  sigma: [0.1]
  repeats: 3
