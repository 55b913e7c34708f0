# Written by `python scripts/adaptation_onoff.py write runs/peers_gen runs/peers_gen_budget:hw-mpc,hw-mpc-scale --from configs/experiments/peers_gen.yaml --out configs/experiments/adaptation_onoff.yaml`:
# every cell of those sweeps whose trace took adapting actions (7), under its condition
# and the same with adaptation off (loop.b: 0). Pairs: scripts/adaptation_onoff.py table runs/adaptation_onoff
name: adaptation_onoff
description: 'adaptation on (the comparison''s cells where it fires) against off (loop.b: 0)'
out: runs/adaptation_onoff
n_jobs: 2
conditions:
  hw-mpc:
    sim: {profile: hardware}
    algorithm:
      loop: {anchor: trace}
      controller: {step_limit: 2.0}
  hw-mpc-noadapt:
    sim: {profile: hardware}
    algorithm:
      loop: {anchor: trace, b: 0}
      controller: {step_limit: 2.0}
  hw-pf_jacobian:
    sim: {profile: hardware}
    algorithm:
      loop: {anchor: trace}
      controller: {step_limit: 2.0, kind: pf_jacobian, pf_noise: 0.3, pf_degrade_mm: 1.0}
  hw-pf_jacobian-noadapt:
    sim: {profile: hardware}
    algorithm:
      loop: {anchor: trace, b: 0}
      controller: {step_limit: 2.0, kind: pf_jacobian, pf_noise: 0.3, pf_degrade_mm: 1.0}
  hw-mpc-scale:
    sim: {profile: hardware}
    algorithm:
      loop: {anchor: trace}
      controller: {step_limit: 2.0}
      mpc: {scale_to_limit: true}
  hw-mpc-scale-noadapt:
    sim: {profile: hardware}
    algorithm:
      loop: {anchor: trace, b: 0}
      controller: {step_limit: 2.0}
      mpc: {scale_to_limit: true}
grid:
- condition: [hw-mpc, hw-mpc-noadapt]
  variant: [default]
  object: ['gen:convex:15']
  trajectory: ['gen:curve:0']
  initial: [6]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [hw-mpc, hw-mpc-noadapt]
  variant: [default]
  object: ['gen:convex:17']
  trajectory: ['gen:polygon:1']
  initial: [5]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [hw-mpc, hw-mpc-noadapt]
  variant: [default]
  object: ['gen:convex:17']
  trajectory: ['gen:polygon:2']
  initial: [5]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [hw-mpc, hw-mpc-noadapt]
  variant: [default]
  object: ['gen:convex:17']
  trajectory: ['gen:polygon:2']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [hw-mpc-scale, hw-mpc-scale-noadapt]
  variant: [default]
  object: ['gen:convex:15']
  trajectory: ['gen:curve:0']
  initial: [6]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [hw-pf_jacobian, hw-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:17']
  trajectory: ['gen:polygon:2']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [hw-pf_jacobian, hw-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:4']
  trajectory: ['gen:curve:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
