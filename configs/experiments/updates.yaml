# How the models are kept up to date during a trace (issue 13), on the ideal profile: the default
# (online learning: the GPs re-conditioned after every MPC step with their hyperparameters kept),
# the exact alternative (the hyperparameters re-optimised, warm-started, every 10 online points),
# no online learning at all, and the default fitted by scikit-learn's own GaussianProcessRegressor
# instead of core/gpfit.py (the same numbers: its rows must equal the default's). 20 initial
# actions, 5 objects x 4 trajectories x 3 seeds = 60 traces a row.
name: updates
description: fixed-hyperparameter updates vs re-optimisation vs none, and scikit-learn's fit, ideal profile
out: runs/updates
n_jobs: 2
variants:
  default-reoptimize-10: {base: default, algorithm: {learning: {reoptimize_every: 10}}}
  default-offline:       {base: default, algorithm: {learning: {online: false}}}
  default-sklearn-fit:   {base: default, algorithm: {model: {fitter: sklearn}}}
grid:
  variant: [default, default-reoptimize-10, default-offline, default-sklearn-fit]
  object: [pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane]
  trajectory: [triangle, square, pi, spiral]
  initial: [20]
  sigma: [0.1]
  repeats: 3
