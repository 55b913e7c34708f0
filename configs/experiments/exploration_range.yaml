# Why l = 2: the exploration range and the adapting rule on the hard cases (10 and 15 initial
# actions), 5 objects x 4 trajectories x 5 repeats each (docs/variants.md).
name: exploration_range
description: exploration range l = 1 vs 2, adapting actions by Eq. 5 vs random, at 10 and 15 initial actions
out: runs/exploration_range
n_jobs: 2
variants:
  l1:              {base: default, algorithm: {exploration: {l: 1.0}}}
  l1-adapt-random: {base: default, algorithm: {exploration: {l: 1.0, adapt: random}}}
  l2-adapt-random: {base: default, algorithm: {exploration: {adapt: random}}}
grid:
  variant: [l1, l1-adapt-random, default, l2-adapt-random]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [triangle, square, pi, spiral]
  initial: [10, 15]
  sigma: [0.1]
  repeats: 5
