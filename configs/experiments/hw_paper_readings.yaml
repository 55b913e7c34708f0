# paper_readings.yaml's grid on the hardware profile (configs/profiles/hardware.yaml), and the
# paper variant with the readings that matter on the ideal hand (no dead zone: is the stall the
# simulated hand's doing or the reading's?). 20 initial actions x 5 objects x 4 trajectories x 1
# repeat = 20 traces a row (docs/variants.md, "The literal variant's stall").
name: hw_paper_readings
description: the paper variant with one reading changed at a time, and both variants at 0.25 and 1.5 mm waypoint spacing, hardware and ideal profiles
out: runs/hw_paper_readings
n_jobs: 2
conditions:
  hardware: {sim: {profile: hardware}}
  ideal: {}
variants:
  default-spacing-1.5: {base: default, algorithm: {loop: {waypoint_spacing: 1.5}}}
  paper-aim-ahead:     {base: paper, algorithm: {mpc: {aim_offset: 1}}}
  paper-spacing-1.5:   {base: paper, algorithm: {loop: {waypoint_spacing: 1.5}}}
  paper-sigma-std:     {base: paper, algorithm: {mpc: {noise: std}}}
  paper-affine-mean:   {base: paper, algorithm: {model: {mean: affine}}}
  paper-alpha-1.5:     {base: paper, algorithm: {loop: {alpha: 1.5}}}
  paper-aim-ahead-affine-mean: {base: paper, algorithm: {mpc: {aim_offset: 1}, model: {mean: affine}}}
grid:
  - condition: [hardware]
    variant: [default, default-spacing-1.5, paper, paper-aim-ahead, paper-spacing-1.5, paper-sigma-std,
              paper-affine-mean, paper-alpha-1.5, paper-aim-ahead-affine-mean]
    object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
    trajectory: [triangle, square, pi, spiral]
    initial: [20]
    sigma: [0.1]
    repeats: 1
  - condition: [ideal]
    variant: [paper, paper-aim-ahead, paper-affine-mean, paper-aim-ahead-affine-mean]
    object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
    trajectory: [triangle, square, pi, spiral]
    initial: [20]
    sigma: [0.1]
    repeats: 1
