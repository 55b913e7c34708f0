# Forced adaptation (issue 11, must-show 3): a low update threshold (gamma 0.5 mm) and few initial
# actions (5) make the default adapt often, on both profiles. Three ways to adapt side by side:
# Eq. 5's density choice (the paper's, the default's so far), mirrored pairs spread over the
# control plane (`exploration.adapt: spread`), and no adaptation at all (gamma 1000 mm). The
# report's runs.csv gives each trace's longest run of identical adapting controls
# (adapt_repeat_max), its dataset size and its fit time.
name: forced_adaptation
description: adapting with Eq. 5, with spread mirrored pairs, or not at all; gamma 0.5 mm, 5 initial actions
out: runs/forced_adaptation
n_jobs: 2
conditions:
  ideal-density: {algorithm: {loop: {gamma: 0.5}, exploration: {adapt: density}}}
  ideal-spread:  {algorithm: {loop: {gamma: 0.5}, exploration: {adapt: spread}}}
  ideal-none:    {algorithm: {loop: {gamma: 1000.0}}}
  hw-density:    {sim: {profile: hardware}, algorithm: {loop: {gamma: 0.5}, exploration: {adapt: density}}}
  hw-spread:     {sim: {profile: hardware}, algorithm: {loop: {gamma: 0.5}, exploration: {adapt: spread}}}
  hw-none:       {sim: {profile: hardware}, algorithm: {loop: {gamma: 1000.0}}}
grid:
  condition: [hw-density, hw-spread, hw-none, ideal-density, ideal-spread, ideal-none]
  variant: [default]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [square, spiral]
  initial: [5]
  sigma: [0.1]
  repeats: 1
