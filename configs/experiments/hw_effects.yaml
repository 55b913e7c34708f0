# Each effect of the hardware profile, measured: the hardware profile with one effect switched off
# (no-X, leave-one-out) and the ideal hand with only that effect (only-X, add-one), beside the full
# profile and the ideal hand; both variants, 20 initial actions, 5 objects x 4 trajectories, one
# seed (20 traces a row: 3 seeds would take about 3 hours on two cores).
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
  only-camera: {sim: {profile: hardware, effects: {calibration: {enabled: false}, servo: {enabled: false}, friction: {enabled: false}, regrasp: {enabled: false}}}}
  only-calibration: {sim: {profile: hardware, effects: {camera: {enabled: false}, servo: {enabled: false}, friction: {enabled: false}, regrasp: {enabled: false}}}}
  only-servo: {sim: {profile: hardware, effects: {camera: {enabled: false}, calibration: {enabled: false}, friction: {enabled: false}, regrasp: {enabled: false}}}}
  only-friction: {sim: {profile: hardware, effects: {camera: {enabled: false}, calibration: {enabled: false}, servo: {enabled: false}, regrasp: {enabled: false}}}}
  only-regrasp: {sim: {profile: hardware, effects: {camera: {enabled: false}, calibration: {enabled: false}, servo: {enabled: false}, friction: {enabled: false}}}}
grid:
  condition: [ideal, hardware, no-camera, no-calibration, no-servo, no-friction, no-regrasp, only-camera, only-calibration, only-servo, only-friction, only-regrasp]
  variant: [default, paper]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [triangle, square, pi, spiral]
  initial: [20]
  sigma: [0.1]
  repeats: 1
