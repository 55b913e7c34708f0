"""A third backend, defined outside selfid: a linear plant with noise, registered with one call.

Importing this module registers the backend ``toy``. It also serves the tests that stop a
running command: with ``block_after: N`` the plant, after N executed steps, appends its pid to
``marker`` (a line) and waits there (in small sleeps, so signals are handled), so a test can signal the
process at a known point instead of racing it.
"""

import os
import time

import numpy as np

from selfid_cli.core.params import param, params
from selfid_cli.core.plant import GraspLost, Observation, PlantBase, PlantFault, PlantStatus
from selfid_cli.errors import UserError
from selfid_cli.plants import registry


@params
class ToyConfig:
    gain: tuple[float, float, float, float] = param(default=(0.3, -0.2, 0.25, 0.35), help="the map A (2 x 2, row-major), mm per unit")
    noise_mm: float = param(default=0.02, help="measurement noise, each axis, mm", ge=0)
    travel_units: float = param(default=50.0, help="targets are limited to +-travel, action units", gt=0)
    block_after: int = param(default=0, help="after this many steps, write the marker and wait (0: never)", ge=0)
    marker: str = param(default="", help="file the plant writes its pid to when it starts waiting")
    fail_at_start: str = param(default="", help="the plant's setup fails: 'user' (a UserError, as a port that cannot "
                               "be opened), 'fault' (a PlantFault, as a servo that stops answering), 'grasp' (the start "
                               "grasp does not hold: GraspLost); '': it does not")


class ToyPlant(PlantBase):
    """z_{t+1} = z_t + A u, measured with Gaussian noise; targets bounded to +-travel."""

    control_dim = 2

    def __init__(self, cfg: ToyConfig, seed: np.random.SeedSequence):
        self.cfg = cfg
        self.A = np.asarray(cfg.gain, float).reshape(2, 2)
        self.rng = np.random.default_rng(seed)
        self.z = np.array([0.0, 80.0, 30.0])
        self.targets = np.zeros(2)
        self.steps = 0
        self.closed = False
        failure = {"user": UserError("toy: cannot open the toy's port (test)"),
                   "fault": PlantFault("toy: servo 9 stopped answering during setup (test)"),
                   "grasp": GraspLost("toy: the start grasp did not hold (test)")}.get(cfg.fail_at_start)
        if failure is not None:
            raise failure

    def _obs(self, **kw):
        z = self.z + self.rng.normal(0.0, self.cfg.noise_mm, 3)
        return Observation(z=z, z_true=self.z.copy(), targets=self.targets.copy(), **kw)

    def observe(self):
        return self._obs()

    def execute(self, u):
        u = np.asarray(u, float)
        lim = self.cfg.travel_units
        new = np.clip(self.targets + u, -lim, lim)
        applied = new - self.targets
        self.targets = new
        self.z = self.z + np.r_[self.A @ applied, 0.0]
        self.steps += 1
        if self.cfg.block_after and self.steps == self.cfg.block_after:
            with open(self.cfg.marker, "a") as f:  # one line per waiting plant (a sweep's workers share it)
                f.write(f"{os.getpid()}\n")
            while True:  # until a signal ends the process
                time.sleep(0.01)
        return self._obs(requested=u, applied=applied)

    def bounds(self):
        lim = self.cfg.travel_units
        return np.full(2, -lim), np.full(2, lim)

    def status(self):
        lo, hi = self.bounds()
        return PlantStatus(self.targets.copy(), lo, hi, np.zeros(2), "N", True)

    def close(self):
        self.closed = True


TOY = registry.register(registry.Backend(
    name="toy", summary="a linear plant with noise (tests)", config_type=ToyConfig,
    build=lambda cfg, obj, seed, session_seed: ToyPlant(cfg, seed), controls=lambda cfg: 2))
