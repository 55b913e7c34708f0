# The default and the published peer at small exploratory budgets (issue 23): pf_jacobian at
# its paper's own budget (about 5 exploratory iterations: 5.43 +- 2.77) and the default at 6,
# each at both, beside peers_gen.yaml's 12; the same rule, settings and 100 held-out traces.
# hw-mpc-scale: the default with mpc.scale_to_limit, as in peers_gen.yaml.
name: peers_gen_budget
description: the default and pf_jacobian at 5 and 6 initial actions on 100 generated held-out traces
out: runs/peers_gen_budget
n_jobs: 2
conditions:
  hw-mpc: {sim: {profile: hardware}, algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0}}}
  hw-mpc-scale: {sim: {profile: hardware}, algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0}, mpc: {scale_to_limit: true}}}
  hw-pf_jacobian: {sim: {profile: hardware}, algorithm: {loop: {anchor: trace}, controller: {step_limit: 2.0, kind: pf_jacobian, pf_noise: 0.3, pf_degrade_mm: 1.0}}}
grid:
  condition: [hw-mpc, hw-mpc-scale, hw-pf_jacobian]
  variant: [default]
  object: [gen:convex:0, gen:convex:1, gen:convex:2, gen:convex:3, gen:convex:4, gen:convex:5, gen:convex:6, gen:convex:7, gen:convex:8, gen:convex:9, gen:convex:10, gen:convex:11, gen:convex:12, gen:convex:13, gen:convex:14, gen:convex:15, gen:convex:16, gen:convex:17, gen:convex:18, gen:convex:19]
  trajectory: [gen:polygon:0, gen:polygon:1, gen:polygon:2, gen:curve:0, gen:curve:1]
  initial: [5, 6]
  sigma: [0.1]
  repeats: 1
