# Issue 3's check: both variants, 20 initial actions, 4 trajectories x 5 objects x 3 seeds,
# and model transfer from the orange cube (25 actions) to the four other objects.
name: variants
description: default vs paper variant, 20 initial actions, all objects and trajectories, 3 seeds; transfer from the orange cube
out: runs/variants
n_jobs: 2
grid:
  variant: [default, paper]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [triangle, square, pi, spiral]
  initial: [20]
  sigma: [0.1]
  repeats: 3
transfer:
  variant: [default, paper]
  source_object: orange_cube
  source_initial: 25
  objects: [pill_bottle, mustard_bottle, apple, toy_airplane]
  trajectory: [triangle, square, pi, spiral]
  repeats: 1
