"""SimPlant: the simulated Model O as a Plant.

Quasi-static steps: an action adds u (action units) to the servo targets, which are clipped to
their range and quantized to servo ticks; MuJoCo then runs until every joint velocity is below
``physics.settle_velocity`` (checked every ``settle_chunk`` steps, capped at ``max_settle_steps``).
The measured POM is the true one plus Gaussian noise from the plant's own seeded Generator; the
true POM is reported beside it and never used by the algorithms.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from selfid_cli.core.plant import GraspLost, Observation, PlantBase, PlantFault, PlantStatus
from selfid_cli.plants.sim.config import SimConfig
from selfid_cli.plants.sim.mjcf import build_mjcf
from selfid_cli.plants.sim.objects import ObjectConfig

FINGER_NAMES = ("finger A (the two coupled fingers)", "finger B (the thumb)")


@dataclasses.dataclass
class SimState:
    """A snapshot of the simulation (for workspace scans that explore and come back)."""

    data: mujoco.MjData
    targets: np.ndarray


class SimPlant(PlantBase):
    """The planar Model O in MuJoCo holding one object. ``seed`` seeds the measurement noise."""

    control_dim = 2

    def __init__(self, cfg: SimConfig, obj: ObjectConfig, seed: int | np.random.SeedSequence = 0):
        self.cfg = cfg
        self.obj = obj
        self.xml = build_mjcf(cfg, obj)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        self._rng = np.random.default_rng(seed)
        m = self.model
        self._obj_body = m.body("object").id
        self._finger_bodies = (
            {m.body("A1").id, m.body("A2").id},
            {m.body("B1").id, m.body("B2").id},
        )
        self._pom_site = m.site("pom").id
        self._qvel_tol = cfg.physics.settle_velocity
        self._lower = np.zeros(2)
        self._upper = np.full(2, cfg.actuator.target_max_units)
        self._targets = np.zeros(2)
        self._force6 = np.zeros(6)
        self.last_settle_steps = 0
        self._grasp()

    # -- physics ------------------------------------------------------------------------------
    def _apply_targets(self) -> None:
        act = self.cfg.actuator
        t = self._targets
        if act.ticks_per_rev:
            t = np.round(t / act.units_per_tick) * act.units_per_tick
        self.data.ctrl[:] = t * act.mm_per_unit / 1000.0

    def _settle(self, cap: int | None = None) -> int:
        ph = self.cfg.physics
        cap = ph.max_settle_steps if cap is None else cap
        n = 0
        m, d = self.model, self.data
        while n < cap:
            mujoco.mj_step(m, d, nstep=ph.settle_chunk)
            n += ph.settle_chunk
            if np.max(np.abs(d.qvel)) < self._qvel_tol:
                break
        self.last_settle_steps = n
        return n

    def touching(self) -> tuple[bool, bool]:
        """Does finger A / the thumb press on the object (normal force above the threshold)?"""
        m, d = self.model, self.data
        found = [False, False]
        thr = self.cfg.grasp.min_contact_force_N
        for i in range(d.ncon):
            c = d.contact[i]
            b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
            if b1 == self._obj_body:
                other = b2
            elif b2 == self._obj_body:
                other = b1
            else:
                continue
            for k in (0, 1):
                if not found[k] and other in self._finger_bodies[k]:
                    mujoco.mj_contactForce(m, d, i, self._force6)
                    if self._force6[0] > thr:
                        found[k] = True
        return found[0], found[1]

    def _grasp(self) -> None:
        """Close each finger until it touches the held object, squeeze, let go (deterministic)."""
        g = self.cfg.grasp
        d = self.data
        d.eq_active[0] = 1
        mujoco.mj_forward(self.model, d)
        step = g.close_step_units
        while True:
            touch = self.touching()
            if all(touch):
                break
            for k in (0, 1):
                if not touch[k]:
                    self._targets[k] += step
            if np.any(self._targets > self._upper):
                raise GraspLost(f"the fingers closed fully without touching {self.obj.name!r}: "
                                "is the object placed between them?")
            self._apply_targets()
            self._settle()
        self._targets = np.minimum(self._targets + g.preload_units, self._upper)
        self._apply_targets()
        self._settle()
        d.eq_active[0] = 0
        self._settle(cap=20 * self.cfg.physics.max_settle_steps)
        self._check_grasp()

    def _check_grasp(self) -> None:
        touch = self.touching()
        for k in (0, 1):
            if not touch[k]:
                raise GraspLost(f"{FINGER_NAMES[k]} lost contact with {self.obj.name!r} "
                                f"(targets {self._targets.round(2).tolist()} units)")

    # -- Plant interface ----------------------------------------------------------------------
    def true_pom(self) -> np.ndarray:
        """The true POM (3,), mm."""
        return self.data.site_xpos[self._pom_site] * 1000.0

    def observe(self) -> Observation:
        z_true = self.true_pom().copy()
        z = z_true + self._rng.normal(0.0, self.cfg.noise.pom_std_mm, size=3)
        return Observation(z=z, z_true=z_true, targets=self._targets.copy())

    def execute(self, u: np.ndarray) -> Observation:
        u = np.asarray(u, dtype=float).reshape(self.control_dim)
        if not np.all(np.isfinite(u)):
            raise PlantFault(f"refusing a non-finite control {u.tolist()}")
        new = np.clip(self._targets + u, self._lower, self._upper)
        applied = new - self._targets
        self._targets = new
        self._apply_targets()
        self._settle()
        self._check_grasp()
        obs = self.observe()
        return dataclasses.replace(obs, requested=u, applied=applied)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self._lower.copy(), self._upper.copy()

    def headroom(self) -> tuple[np.ndarray, np.ndarray]:
        return self._lower - self._targets, self._upper - self._targets

    def tendon_forces(self) -> np.ndarray:
        """Tendon force of finger A (both coupled fingers together) and the thumb, N."""
        return self.data.actuator_force.copy()

    def force_limits(self) -> np.ndarray:
        return -self.model.actuator_forcerange[:, 0] + self.model.actuator_forcerange[:, 1]

    def status(self) -> PlantStatus:
        touch = self.touching()
        return PlantStatus(targets=self._targets.copy(), lower=self._lower.copy(), upper=self._upper.copy(),
                           loads=self.tendon_forces(), load_units="N", grasp_held=all(touch),
                           force_limits=self.force_limits(), settle_steps=self.last_settle_steps,
                           detail={"touching": list(touch)})

    def close(self) -> None:
        """Nothing to release in simulation."""

    # -- for tools (plant check, workspace scan) ----------------------------------------------
    def snapshot(self) -> SimState:
        d = mujoco.MjData(self.model)
        mujoco.mj_copyData(d, self.model, self.data)
        return SimState(d, self._targets.copy())

    def restore(self, state: SimState) -> None:
        mujoco.mj_copyData(self.data, self.model, state.data)
        self._targets = state.targets.copy()
