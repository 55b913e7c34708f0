# Each departure of the default variant from the paper, measured: the default with one switch
# set back to the paper's reading, and the paper with one switch of the default (docs/variants.md).
name: ablation
description: leave-one-out from the default variant and add-one to the paper variant, 20 initial actions, 60 traces each
out: runs/ablation
n_jobs: 2
variants:
  default-iid-exploration: {base: default, algorithm: {exploration: {mirrored: false}}}
  default-constant-mean:   {base: default, algorithm: {model: {mean: constant}}}
  default-aim-nearest:     {base: default, algorithm: {mpc: {aim_offset: 0}}}
  default-sigma-variance:  {base: default, algorithm: {mpc: {noise: variance}}}
  default-pom-3d:          {base: default, algorithm: {model: {pom_dims: 3}}}
  default-no-clip:         {base: default, algorithm: {mpc: {clip_to_bounds: false}}}
  paper-mirrored:          {base: paper, algorithm: {exploration: {mirrored: true}}}
  paper-affine-mean:       {base: paper, algorithm: {model: {mean: affine}}}
  paper-aim-ahead:         {base: paper, algorithm: {mpc: {aim_offset: 1}}}
grid:
  variant: [default, paper, default-iid-exploration, default-constant-mean, default-aim-nearest,
            default-sigma-variance, default-pom-3d, default-no-clip, paper-mirrored, paper-affine-mean,
            paper-aim-ahead]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [triangle, square, pi, spiral]
  initial: [20]
  sigma: [0.1]
  repeats: 3
