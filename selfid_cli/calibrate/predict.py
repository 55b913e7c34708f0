"""How well the first k actions of a grasp predict the next steps' motion (a hand statistic).

A small GP regression in plain numpy (the project's models are GPs of the control's effect,
docs/architecture.md): inputs the normalised controls, outputs the POM's motion, an RBF kernel
whose length scale and noise are chosen by the marginal likelihood over a fixed grid (no
optimizer, no seeds: the same data always give the same number).
"""

from __future__ import annotations

import numpy as np

from selfid_cli.calibrate.series import HELD_TOL, Series

LENGTH_SCALES = (0.25, 0.5, 1.0, 2.0, 4.0)   # in typical steps
NOISE_RATIOS = (1e-3, 1e-2, 0.1, 0.3, 1.0)   # noise variance over signal variance


def _rbf(a: np.ndarray, b: np.ndarray, ell: float) -> np.ndarray:
    d2 = ((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=-1)
    return np.exp(-0.5 * d2 / ell**2)


def gp_predict(X: np.ndarray, Y: np.ndarray, Xs: np.ndarray) -> np.ndarray:
    """The posterior mean at Xs (M, C) of a GP fitted to X (k, C) -> Y (k, D).

    Y is centred on its mean and scaled by its overall std; the kernel is s2 (RBF(ell) + r I),
    s2 the scaled targets' variance (1), (ell, r) the pair of LENGTH_SCALES x NOISE_RATIOS with
    the largest log marginal likelihood summed over the D outputs.
    """
    mean = Y.mean(axis=0)
    scale = float(Y.std()) or 1.0
    y = (Y - mean) / scale
    best, best_lml = None, -np.inf
    for ell in LENGTH_SCALES:
        K0 = _rbf(X, X, ell)
        for r in NOISE_RATIOS:
            K = K0 + (r + 1e-8) * np.eye(len(X))
            try:
                L = np.linalg.cholesky(K)
            except np.linalg.LinAlgError:
                continue
            alpha = np.linalg.solve(L.T, np.linalg.solve(L, y))
            lml = -0.5 * float((y * alpha).sum()) - y.shape[1] * float(np.log(np.diag(L)).sum())
            if lml > best_lml:
                best, best_lml = (ell, alpha), lml
    if best is None:
        return np.tile(mean, (len(Xs), 1))
    ell, alpha = best
    return mean + scale * (_rbf(Xs, X, ell) @ alpha)


def explained(dz: np.ndarray, pred: np.ndarray) -> float:
    """The share of the motion explained: 1 - sum |dz - pred|^2 / sum |dz|^2 (1: all of it; 0: no
    better than predicting no motion; below 0: worse). NaN when nothing moved."""
    total = float((dz**2).sum())
    return 1.0 - float(((dz - pred) ** 2).sum()) / total if total > 0 else float("nan")


def predictability(series: Series, v: np.ndarray, k: int, horizon: int) -> float:
    """predict_k{k}: for each episode with at least k + horizon steps from its first step that
    does not hold the controls (scripted sessions, phase 'script', are left out), a GP (``gp_predict``) fitted
    on its first k steps (normalised control -> dz) predicts the dz of the next ``horizon`` steps
    from their controls; the statistic is the median over episodes of the share of that motion
    explained (``explained``). NaN if no episode is long enough."""
    scores = []
    still = np.abs(v).max(axis=1) < HELD_TOL if len(v) else np.zeros(0, bool)
    for ix in series.episodes():
        if series.phase is not None and np.all(series.phase[ix] == "script"):
            continue  # a scripted session (`hardware characterize`) is no run of the algorithm
        ix = ix[np.argmax(~still[ix]):] if (~still[ix]).any() else ix[:0]  # from its first moving control
        if len(ix) < k + horizon:
            continue
        fit, test = ix[:k], ix[k:k + horizon]
        score = explained(series.dz[test], gp_predict(v[fit], series.dz[fit], v[test]))
        if np.isfinite(score):
            scores.append(score)
    return float(np.median(scores)) if scores else float("nan")
