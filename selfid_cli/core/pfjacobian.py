"""``pf_jacobian``: the published peer on this hand, Grace, Chanrungmaneekul, Hang and Dollar,
"Direct Self-Identification of Inverse Jacobians for Dexterous Manipulation Through Particle
Filtering" (ICRA 2024), as its method is summarised in /work/shared/reference/NOTES.md.

What follows the paper (its summary): the state estimated is the inverse Jacobian G itself, a
C x D matrix mapping a desired POM displacement to an actuation increment (u = G dz); a particle
filter carries it; the particles start around what the exploratory motions imply; each executed
action and its observed motion reweight them by how well each particle explains the pair; the
population is resampled with a small jitter; the control is the estimate applied to the
displacement toward the next waypoint; exploration resumes when the estimate stops explaining
the motion.

What the summary does not give, chosen here and fixed across every comparison (the defaults of
``algorithm.controller``, docs/controllers.md; pf_noise and pf_degrade_mm by
scripts/tune_controllers.py on generated tuning tasks): 200 particles; the first ones drawn around the
least-squares inverse Jacobian of the exploration, spread 0.5 of its size (Frobenius norm); a
Gaussian likelihood on the control residual |u - G dz| with std ``pf_noise`` = 0.3 action units;
systematic resampling when the effective sample size falls below half the particles, with a
Gaussian jitter of 0.05 of the estimate's size; the estimate is the weighted mean; it has
"degraded" after two steps in a row whose motion its forward map (the pseudo-inverse of G)
mispredicts by more than ``pf_degrade_mm`` = 1.0 mm, and then the loop re-explores with its
adapting actions (loop.b), which the filter then takes in too, its particles widened again by
the first spread. The exploration itself is the loop's (``--initial`` actions, the same for every
controller); the paper reports 5.43 +- 2.77 exploratory iterations.
"""

from __future__ import annotations

import numpy as np

from selfid_cli.core.controllers import ControllerParams, Decision, aim
from selfid_cli.core.model import Dataset


def _size(G: np.ndarray) -> float:
    return max(float(np.linalg.norm(G)), 1e-6)


class PFJacobianController:
    """A particle filter over inverse Jacobians G (C x dims), and the control G (w - z)."""

    def __init__(self, cfg: ControllerParams, dims: int, rng: np.random.Generator):
        self.cfg, self.dims, self.rng = cfg, dims, rng
        self.P: np.ndarray | None = None   # (N, C, dims) particles
        self.logw = np.zeros(0)
        self.seen = 0                      # dataset rows already filtered
        self.surprises = 0
        self.resamples = 0
        self._maps: tuple[np.ndarray, np.ndarray] | None = None  # (G, pinv G) of the current particles

    def _estimate_maps(self) -> tuple[np.ndarray, np.ndarray]:
        """The estimate G and its forward map pinv(G), computed once per filter state (decide and
        then learn use the same ones; every update and reset clears them)."""
        if self._maps is None:
            G = self.estimate()
            self._maps = (G, np.linalg.pinv(G))
        return self._maps

    # -- the filter -----------------------------------------------------------------------
    def estimate(self) -> np.ndarray:
        """The weighted mean of the particles, (C, dims)."""
        assert self.P is not None, "pf_jacobian needs exploration data first"
        w = np.exp(self.logw - self.logw.max())
        return np.tensordot(w / w.sum(), self.P, axes=1)

    def _spread(self, centre: np.ndarray, share: float) -> np.ndarray:
        N, (C, D) = self.cfg.particles, centre.shape
        std = share * _size(centre) / np.sqrt(C * D)
        return centre[None] + std * self.rng.standard_normal((N, C, D))

    def update(self, u: np.ndarray, dz: np.ndarray) -> None:
        """Reweight by how well each particle explains (u, dz); resample when the weights collapse."""
        assert self.P is not None
        self._maps = None
        r = np.asarray(u, dtype=float)[None, :] - self.P @ np.asarray(dz, dtype=float)[: self.dims]
        self.logw = self.logw - 0.5 * (r * r).sum(axis=1) / self.cfg.pf_noise ** 2
        self.logw -= self.logw.max()
        w = np.exp(self.logw)
        w /= w.sum()
        N = len(w)
        if 1.0 / float(w @ w) < N / 2:  # systematic resampling, then a small jitter
            pos = (self.rng.uniform() + np.arange(N)) / N
            idx = np.minimum(np.searchsorted(np.cumsum(w), pos), N - 1)
            est = np.tensordot(w, self.P, axes=1)
            C, D = est.shape
            jitter = self.cfg.pf_jitter * _size(est) / np.sqrt(C * D)
            self.P = self.P[idx] + jitter * self.rng.standard_normal(self.P.shape)
            self.logw = np.zeros(N)
            self.resamples += 1

    # -- the Controller interface -------------------------------------------------------------
    def reset(self, data: Dataset, model) -> None:
        """After the exploration: particles around its least-squares G, then every pair filtered.
        After a re-exploration: the particles widened again, then the new pairs filtered."""
        U, dZ = data.U, data.dZ[:, : self.dims]
        self._maps = None
        if self.P is None or len(data) < self.seen:
            G0 = np.linalg.lstsq(dZ, U, rcond=None)[0].T  # U ~ dZ G^T
            self.P, self.seen = self._spread(G0, self.cfg.pf_spread), 0
        else:
            self.P = self._spread(self.estimate(), self.cfg.pf_spread)
        self.logw = np.zeros(len(self.P))
        for u, dz in zip(U[self.seen:], dZ[self.seen:]):
            self.update(u, dz)
        self.seen = len(data)
        self.surprises = 0

    def decide(self, z, W, rng, bounds):
        z, target = aim(z, W, self.cfg.lookahead, self.dims)
        G, G_inv = self._estimate_maps()
        u = G @ (target - z)
        pred = z + G_inv @ u
        return Decision(u, np.vstack([z, pred]), float(np.linalg.norm(pred - target)), 1)

    def learn(self, u, dz):
        dz = np.asarray(dz, dtype=float)[: self.dims]
        miss = float(np.linalg.norm(self._estimate_maps()[1] @ np.asarray(u, dtype=float) - dz))
        self.surprises = self.surprises + 1 if miss > self.cfg.pf_degrade_mm else 0
        self.update(u, dz)

    def degraded(self) -> bool:
        if self.surprises >= 2:
            self.surprises = 0
            return True
        return False
