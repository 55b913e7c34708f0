# Written by `python scripts/adaptation_onoff.py write runs/peers_gen_realhand runs/peers_gen_budget_realhand:rh-mpc,rh-mpc-scale --from configs/experiments/peers_gen_realhand.yaml --out configs/experiments/adaptation_onoff_realhand.yaml`:
# every cell of those sweeps whose trace took adapting actions (56), under its condition
# and the same with adaptation off (loop.b: 0). Pairs: scripts/adaptation_onoff.py table runs/adaptation_onoff_realhand
name: adaptation_onoff_realhand
description: 'adaptation on (the comparison''s cells where it fires) against off (loop.b: 0)'
out: runs/adaptation_onoff_realhand
n_jobs: 2
config: configs/profiles/realhand.yaml
conditions:
  rh-broyden:
    algorithm:
      loop: {anchor: trace}
      controller: {step_limit: 2.0, kind: broyden, lookahead: 1}
  rh-broyden-noadapt:
    algorithm:
      loop: {anchor: trace, b: 0}
      controller: {step_limit: 2.0, kind: broyden, lookahead: 1}
  rh-mpc:
    algorithm:
      loop: {anchor: trace}
      controller: {step_limit: 2.0}
  rh-mpc-noadapt:
    algorithm:
      loop: {anchor: trace, b: 0}
      controller: {step_limit: 2.0}
  rh-pf_jacobian:
    algorithm:
      loop: {anchor: trace}
      controller: {step_limit: 2.0, kind: pf_jacobian, pf_noise: 0.3, pf_degrade_mm: 0.5}
  rh-pf_jacobian-noadapt:
    algorithm:
      loop: {anchor: trace, b: 0}
      controller: {step_limit: 2.0, kind: pf_jacobian, pf_noise: 0.3, pf_degrade_mm: 0.5}
  rh-mpc-scale:
    algorithm:
      loop: {anchor: trace}
      controller: {step_limit: 2.0}
      mpc: {scale_to_limit: true}
  rh-mpc-scale-noadapt:
    algorithm:
      loop: {anchor: trace, b: 0}
      controller: {step_limit: 2.0}
      mpc: {scale_to_limit: true}
grid:
- condition: [rh-broyden, rh-broyden-noadapt]
  variant: [default]
  object: ['gen:convex:3']
  trajectory: ['gen:polygon:2']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-mpc, rh-mpc-noadapt]
  variant: [default]
  object: ['gen:convex:14']
  trajectory: ['gen:polygon:0']
  initial: [5]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-mpc, rh-mpc-noadapt]
  variant: [default]
  object: ['gen:convex:14']
  trajectory: ['gen:polygon:2']
  initial: [5]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-mpc, rh-mpc-noadapt]
  variant: [default]
  object: ['gen:convex:17']
  trajectory: ['gen:polygon:2']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-mpc-scale, rh-mpc-scale-noadapt]
  variant: [default]
  object: ['gen:convex:14']
  trajectory: ['gen:curve:1']
  initial: [5]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-mpc-scale, rh-mpc-scale-noadapt]
  variant: [default]
  object: ['gen:convex:14']
  trajectory: ['gen:polygon:2']
  initial: [5]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-mpc-scale, rh-mpc-scale-noadapt]
  variant: [default]
  object: ['gen:convex:15']
  trajectory: ['gen:polygon:1']
  initial: [5]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-mpc-scale, rh-mpc-scale-noadapt]
  variant: [default]
  object: ['gen:convex:15']
  trajectory: ['gen:polygon:1']
  initial: [6]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-mpc-scale, rh-mpc-scale-noadapt]
  variant: [default]
  object: ['gen:convex:15']
  trajectory: ['gen:polygon:2']
  initial: [5]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-mpc-scale, rh-mpc-scale-noadapt]
  variant: [default]
  object: ['gen:convex:16']
  trajectory: ['gen:polygon:1']
  initial: [6]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-mpc-scale, rh-mpc-scale-noadapt]
  variant: [default]
  object: ['gen:convex:4']
  trajectory: ['gen:polygon:1']
  initial: [5]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-mpc-scale, rh-mpc-scale-noadapt]
  variant: [default]
  object: ['gen:convex:4']
  trajectory: ['gen:polygon:1']
  initial: [6]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-mpc-scale, rh-mpc-scale-noadapt]
  variant: [default]
  object: ['gen:convex:4']
  trajectory: ['gen:polygon:2']
  initial: [5]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-mpc-scale, rh-mpc-scale-noadapt]
  variant: [default]
  object: ['gen:convex:4']
  trajectory: ['gen:polygon:2']
  initial: [6]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-mpc-scale, rh-mpc-scale-noadapt]
  variant: [default]
  object: ['gen:convex:9']
  trajectory: ['gen:curve:0']
  initial: [6]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:0']
  trajectory: ['gen:curve:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:1']
  trajectory: ['gen:curve:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:1']
  trajectory: ['gen:curve:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:1']
  trajectory: ['gen:polygon:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:1']
  trajectory: ['gen:polygon:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:1']
  trajectory: ['gen:polygon:2']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:10']
  trajectory: ['gen:curve:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:12']
  trajectory: ['gen:curve:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:12']
  trajectory: ['gen:polygon:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:12']
  trajectory: ['gen:polygon:2']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:13']
  trajectory: ['gen:curve:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:13']
  trajectory: ['gen:curve:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:13']
  trajectory: ['gen:polygon:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:15']
  trajectory: ['gen:curve:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:17']
  trajectory: ['gen:curve:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:17']
  trajectory: ['gen:curve:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:17']
  trajectory: ['gen:polygon:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:17']
  trajectory: ['gen:polygon:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:17']
  trajectory: ['gen:polygon:2']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:18']
  trajectory: ['gen:curve:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:19']
  trajectory: ['gen:curve:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:19']
  trajectory: ['gen:curve:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:2']
  trajectory: ['gen:curve:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:2']
  trajectory: ['gen:polygon:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:3']
  trajectory: ['gen:curve:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:3']
  trajectory: ['gen:curve:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:3']
  trajectory: ['gen:polygon:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:3']
  trajectory: ['gen:polygon:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:3']
  trajectory: ['gen:polygon:2']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:4']
  trajectory: ['gen:curve:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:4']
  trajectory: ['gen:curve:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:4']
  trajectory: ['gen:polygon:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:4']
  trajectory: ['gen:polygon:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:4']
  trajectory: ['gen:polygon:2']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:5']
  trajectory: ['gen:curve:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:5']
  trajectory: ['gen:curve:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:5']
  trajectory: ['gen:polygon:2']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:6']
  trajectory: ['gen:curve:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:7']
  trajectory: ['gen:curve:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:8']
  trajectory: ['gen:curve:1']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
- condition: [rh-pf_jacobian, rh-pf_jacobian-noadapt]
  variant: [default]
  object: ['gen:convex:9']
  trajectory: ['gen:curve:0']
  initial: [12]
  sigma: [0.1]
  repeats: 1
  seed0: 0
