# The waypoint spacing of W_i and the floor it puts under Eq. 7's error (docs/variants.md).
name: waypoint_spacing
description: waypoint spacing 0.75, 0.5, 0.35 and 0.25 mm (the default), 20 initial actions, 60 traces each
out: runs/waypoint_spacing
n_jobs: 2
variants:
  spacing-0.75: {base: default, algorithm: {loop: {waypoint_spacing: 0.75}}}
  spacing-0.5:  {base: default, algorithm: {loop: {waypoint_spacing: 0.5}}}
  spacing-0.35: {base: default, algorithm: {loop: {waypoint_spacing: 0.35}}}
grid:
  variant: [spacing-0.75, spacing-0.5, spacing-0.35, default]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [triangle, square, pi, spiral]
  initial: [20]
  sigma: [0.1]
  repeats: 3
