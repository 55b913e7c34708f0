"""Learning while moving: executed MPC steps join the data the GP models are conditioned on.

The paper learns only from exploratory and adapting actions (Sec. IV-A). With
``learning.online`` every executed MPC step (control as applied, observed POM motion) joins the
dataset as well, and both GPs are re-conditioned on it at once with their hyperparameters kept:
the Cholesky factors are extended by the new point (O(n^2), well under a camera frame), and the
hyperparameters are re-optimised, warm-started, only every ``reoptimize_every`` points. The data
the models see stay bounded: the exploratory and adapting points, and the latest ``window`` MPC
steps. With ``forget``, two surprises in a row -- steps whose motion misses the model's
prediction by more than ``forget_mm`` (a bump, a regrasp, slipping contacts) -- drop the older
points that the recent motions contradict (their residual against an affine fit of the recent
steps exceeds ``forget_mm``).
"""

from __future__ import annotations

import numpy as np

from selfid_cli.core.model import Dataset, ManipulationModel
from selfid_cli.core.params import param, params
from selfid_cli.core.records import Phase


@params
class LearningParams:
    """Online learning of the GP models from executed steps (on in the default variant; off: the
    paper, whose models change only at an update)."""

    online: bool = param(default=True, help="executed MPC steps join the data the models are conditioned on (paper: false)")
    window: int = param(default=30, help="the models see at most this many of the latest MPC steps (at most 10^4: the GP's O(n^3) fit)", ge=1, le=10_000)
    reoptimize_every: int = param(
        default=0, help="re-optimise the hyperparameters (warm-started) every this many online points; 0: never", ge=0)
    forget: bool = param(default=False, help="after two surprising steps, drop old points the recent motions contradict")
    forget_mm: float = param(default=0.4, help="a step is a surprise when its motion misses the prediction by more, mm (at most 100)", gt=0, le=100)
    recent: int = param(default=6, help="forgetting: the steps that stand for the new behaviour (3-1000)", ge=3, le=1000)


class OnlineLearner:
    """Which rows of the dataset the models see, and keeping the models conditioned on them.

    The rows seen are kept as the dataset grows (``_sync`` looks only at rows added since), so a
    step costs the same whatever the dataset's size; the models' factors lose the dropped row
    and gain the new one (``ManipulationModel.condition`` with ``removed`` and ``appended``)."""

    def __init__(self, params: LearningParams, dims: int):
        self.params, self.dims = params, dims
        self.forgotten: set[int] = set()
        self.surprises = 0
        self.added = 0
        self._data: Dataset | None = None  # the dataset _active describes, up to row _seen
        self._seen = 0
        self._fixed: list[int] = []   # the rows seen that are not MPC steps, oldest first
        self._mpc: list[int] = []     # the MPC rows not forgotten, oldest first (the latest window are seen)
        self._active: list[int] = []  # the rows the models see, oldest first

    def _sync(self, data: Dataset) -> list[int]:
        if data is not self._data or len(data) < self._seen:  # another dataset: from its start
            self._data, self._seen, self._fixed, self._mpc, self._active = data, 0, [], [], []
        w = self.params.window
        for i in range(self._seen, len(data)):
            if i in self.forgotten:
                continue
            if data.phase[i] != Phase.MPC:
                self._fixed.append(i)
            else:
                self._mpc.append(i)
                if len(self._mpc) > w:
                    self._active.remove(self._mpc[-w - 1])
            self._active.append(i)
        self._seen = len(data)
        return self._active

    def active(self, data: Dataset) -> np.ndarray:
        """Indices of the rows the models are conditioned on, oldest first."""
        return np.array(self._sync(data), dtype=int)

    def training_data(self, data: Dataset) -> Dataset:
        idx = self.active(data)
        return Dataset(data.U[idx], data.dZ[idx], [data.phase[i] for i in idx])

    def after_step(self, data: Dataset, model: ManipulationModel, u: np.ndarray, dz: np.ndarray,
                   rng: np.random.Generator) -> tuple[int, bool]:
        """The executed step (u, dz) joins ``data``; ``model`` is updated in place (or refitted).
        Returns (points forgotten now, whether the hyperparameters were re-optimised)."""
        p = self.params
        miss = float(np.linalg.norm(model.forward(u[None, :])[0] - dz[: self.dims]))
        self.surprises = self.surprises + 1 if miss > p.forget_mm else 0
        before = list(self._sync(data))
        data.add(u, dz, Phase.MPC)
        self.added += 1
        dropped = self._forget(data) if p.forget and self.surprises >= 2 else 0
        after = self._sync(data)
        train = self.training_data(data)
        refit = p.reoptimize_every > 0 and self.added % p.reoptimize_every == 0
        if refit:
            model.fit(train, rng, warm=model)
        else:
            seen = set(after)
            kept = [i for i in before if i in seen]
            if after[: len(kept)] == kept:  # rows dropped, and new ones at the end: the factors updated
                model.condition(train, appended=len(after) - len(kept),
                                removed=[k for k, i in enumerate(before) if i not in seen])
            else:
                model.condition(train)
        return dropped, refit

    def _forget(self, data: Dataset) -> int:
        """Drop the older active points the last ``recent`` steps contradict."""
        idx = self.active(data)
        if len(idx) <= self.params.recent + 2:
            return 0
        recent, old = idx[-self.params.recent:], idx[:-self.params.recent]
        A = np.hstack([data.U[recent], np.ones((len(recent), 1))])
        coef = np.linalg.lstsq(A, data.dZ[recent, : self.dims], rcond=None)[0]
        resid = np.linalg.norm(np.hstack([data.U[old], np.ones((len(old), 1))]) @ coef - data.dZ[old, : self.dims], axis=1)
        bad = old[resid > self.params.forget_mm]
        # never below what a fit needs: keep the best-agreeing old points if too many disagree
        if len(idx) - len(bad) < 4:
            bad = bad[np.argsort(resid[resid > self.params.forget_mm])][: max(0, len(idx) - 4)]
        self.forgotten.update(int(i) for i in bad)
        self.surprises = 0
        if len(bad):  # an MPC row forgotten in the window lets an older one back in
            for i in bad:
                rows = self._mpc if data.phase[i] == Phase.MPC else self._fixed
                rows.remove(int(i))
            self._active = sorted(self._fixed + self._mpc[-self.params.window:])
        return len(bad)
