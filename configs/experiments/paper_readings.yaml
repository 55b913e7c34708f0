# Why the literal (paper) variant stalls, and which reading of the text lets it finish
# (docs/variants.md, "The literal variant's stall"); and Eq. 7 at the project's waypoint spacing
# (0.25 mm) beside a coarse one (1.5 mm) for both variants (docs/variants.md, "A floor under the
# error"). On the calibrated hand (configs/profiles/realhand.yaml); the same grid on the hardware
# profile is hw_paper_readings.yaml. Each paper-* row is the paper variant with one reading
# changed (add-one), or the two its name gives; 20 initial actions x 5 objects x 4 trajectories x 1 repeat = 20 traces a row
# (repeats: 3, 60 traces a row, is the fuller check; the paper variant's runaway traces -- 60 MPC steps
# each followed by b = 3 adapting actions and a refit -- take minutes each on a loaded machine).
name: paper_readings
description: the paper variant with one reading changed at a time, and both variants at 0.25 and 1.5 mm waypoint spacing, calibrated hand
out: runs/paper_readings
n_jobs: 2
config: configs/profiles/realhand.yaml
variants:
  default-spacing-1.5: {base: default, algorithm: {loop: {waypoint_spacing: 1.5}}}
  paper-aim-ahead:     {base: paper, algorithm: {mpc: {aim_offset: 1}}}
  paper-spacing-1.5:   {base: paper, algorithm: {loop: {waypoint_spacing: 1.5}}}
  paper-sigma-std:     {base: paper, algorithm: {mpc: {noise: std}}}
  paper-affine-mean:   {base: paper, algorithm: {model: {mean: affine}}}
  paper-alpha-1.5:     {base: paper, algorithm: {loop: {alpha: 1.5}}}
  paper-budget-300:    {base: paper, algorithm: {loop: {max_steps_per_keypoint: 300}}}
  paper-aim-ahead-affine-mean: {base: paper, algorithm: {mpc: {aim_offset: 1}, model: {mean: affine}}}
  paper-online:        {base: paper, algorithm: {learning: {online: true}}}
  paper-aim-ahead-budget-300: {base: paper, algorithm: {mpc: {aim_offset: 1}, loop: {max_steps_per_keypoint: 300}}}
grid:
  variant: [default, default-spacing-1.5, paper, paper-aim-ahead, paper-spacing-1.5, paper-sigma-std,
            paper-affine-mean, paper-alpha-1.5, paper-budget-300, paper-aim-ahead-affine-mean,
            paper-online, paper-aim-ahead-budget-300]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [triangle, square, pi, spiral]
  initial: [20]
  sigma: [0.1]
  repeats: 1
