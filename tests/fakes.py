"""Small plants for tests of the core: a linear map from controls to POM motion."""

import numpy as np

from selfid_cli.core.plant import GraspLost, Observation, PlantBase, PlantStatus


class LinearPlant(PlantBase):
    """z_{t+1} = z_t + A u (+ a kick at chosen steps) (+ noise). Targets bounded to [lo, hi]."""

    control_dim = 2

    def __init__(self, A=None, noise=0.0, seed=0, kicks=None, lose_at=None, lo=-50.0, hi=50.0):
        self.A = np.array([[0.3, -0.2], [0.25, 0.35]]) if A is None else np.asarray(A, float)
        self.z = np.array([0.0, 80.0, 30.0])
        self.targets = np.zeros(2)
        self.noise = noise
        self.rng = np.random.default_rng(seed)
        self.kicks = dict(kicks or {})
        self.lose_at = lose_at
        self.steps = 0
        self.lo, self.hi = np.full(2, lo), np.full(2, hi)
        self.closed = False

    def _obs(self, **kw):
        z = self.z + self.rng.normal(0, self.noise, 3) if self.noise else self.z.copy()
        return Observation(z=z, z_true=self.z.copy(), targets=self.targets.copy(), **kw)

    def observe(self):
        return self._obs()

    def execute(self, u):
        u = np.asarray(u, float)
        new = np.clip(self.targets + u, self.lo, self.hi)
        applied = new - self.targets
        self.targets = new
        self.steps += 1
        if self.lose_at is not None and self.steps >= self.lose_at:
            raise GraspLost("finger A lost contact (test)")
        self.z = self.z.copy()
        self.z[:2] += self.A @ applied
        if self.steps in self.kicks:
            self.z[:2] += self.kicks[self.steps]
        return self._obs(requested=u, applied=applied)

    def bounds(self):
        return self.lo.copy(), self.hi.copy()

    def headroom(self):
        return self.lo - self.targets, self.hi - self.targets

    def status(self):
        return PlantStatus(self.targets.copy(), self.lo.copy(), self.hi.copy(), np.zeros(2), "N", True)

    def close(self):
        self.closed = True
