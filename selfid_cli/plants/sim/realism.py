"""The real hand's remaining behaviour (effects 8-11 of the hardware profile) and the fixed-rate
stepping regime, as one helper the plant calls at fixed points of a step.

* 8, sensing: noise added to the measured POM (white, plus an AR(1) part that wanders);
* 9, tension_friction: the tendons' friction set before each step from their tension (capstan);
  the pads' softness is in the model itself (mjcf.py);
* 10, stick_slip: the object's friction coefficient drawn per step (random breakaway), and a rare
  slip: the object displaced along the pads the way it last moved, then the hand catches it;
* 11, creep: each tendon gives way in proportion to its tension and the step's duration, and the
  spools hunt by a random walk;
* ``sim.stepping.mode: fixed``: a step lasts one period of a fixed-rate command loop, the spools
  following their targets after a latency with a first-order lag (the servos' response), and the
  POM is measured whether the hand has settled or not -- as the reference data was recorded.

Each effect draws from its own seeded stream, spawned only when one of them applies, so the
other effects' streams and the ideal profile are untouched. Sources and plausible ranges:
docs/sim.md, "The real hand's remaining behaviour".
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from selfid_cli.plants.sim.config import CONTROLS, SimConfig

NEW_EFFECTS = ("sensing", "tension_friction", "stick_slip", "creep")
REFERENCE_TENSION_N = 30.0  # creep's rate is given at this tension (a start grasp's: docs/sim.md)


@dataclasses.dataclass
class RealismState:
    """What the helper carries from step to step (kept in the plant's snapshots)."""

    creep_units: np.ndarray       # how far each tendon has given way, action units
    spools: np.ndarray | None     # fixed stepping: where the spools are, action units
    pending: np.ndarray | None    # fixed stepping: the targets sent but not yet acted on (latency)
    wander: np.ndarray            # the sensing noise's wandering part, mm
    last_motion: np.ndarray       # the object's last motion in the world, mm (a slip's way)
    rng_state: dict


class Realism:
    """Effects 8-11 and fixed stepping for one plant."""

    def __init__(self, cfg: SimConfig, model: mujoco.MjModel, obj_body: int, ss: np.random.SeedSequence):
        self.cfg, self.model = cfg, model
        self.rng = np.random.default_rng(ss)
        self.state = RealismState(np.zeros(CONTROLS), None, None, np.zeros(3), np.zeros(3), {})
        self._obj_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == obj_body]
        self._mu0 = model.geom_friction[self._obj_geoms, 0].copy()
        self._tendon_fl0 = model.tendon_frictionloss.copy()
        self._y_adr = int(model.joint("obj_y").qposadr[0])
        # what stays put for the plant's life, worked out once rather than every step
        self.fixed = cfg.stepping.mode == "fixed"
        self._on = {e: cfg.on(e) for e in NEW_EFFECTS}
        stp, ph = cfg.stepping, cfg.physics
        chunk = ph.settle_chunk
        self._period_steps = max(chunk, int(round(stp.period_ms / 1000.0 / ph.timestep_s / chunk)) * chunk)
        self._latency_steps = int(round(stp.latency_ms / 1000.0 / ph.timestep_s))
        self._alpha = 1.0 - math.exp(-chunk * ph.timestep_s / max(stp.servo_tau_ms / 1000.0, 1e-9))

    @staticmethod
    def applies(cfg: SimConfig) -> bool:
        return cfg.stepping.mode == "fixed" or any(cfg.on(e) for e in NEW_EFFECTS)

    # -- before the physics of a step ---------------------------------------------------------
    def spool_offset(self) -> np.ndarray:
        """Action units to take off the spools' targets: the tendons' creep."""
        return self.state.creep_units

    def before_step(self, data: mujoco.MjData) -> str | None:
        """Friction from tension, a breakaway drawn, and maybe a slip at the step's start (the
        step's physics then catches the object); returns what slipped."""
        cfg, m, st = self.cfg, self.model, self.state
        if self._on["tension_friction"]:
            frac = cfg.effects.tension_friction.tension_fraction
            m.tendon_frictionloss[:] = self._tendon_fl0 + frac * np.abs(data.actuator_force)
        if self._on["stick_slip"]:
            ss = cfg.effects.stick_slip
            if ss.breakaway_spread > 0:
                m.geom_friction[self._obj_geoms, 0] = \
                    self._mu0 * math.exp(ss.breakaway_spread * float(self.rng.standard_normal()))
            if self.rng.random() < ss.slip_per_step and ss.slip_mm > 0:
                # along the pads (the world's y: across them the springs would push it back), the
                # way the object last moved along them (else either way)
                way = float(np.sign(st.last_motion[1])) or float(self.rng.choice((-1.0, 1.0)))
                length = float(self.rng.exponential(ss.slip_mm))
                data.qpos[self._y_adr] += way * length / 1000.0
                mujoco.mj_forward(m, data)
                return f"slip of {length:.2f} mm"
        return None

    # -- the physics of a step in the fixed regime ---------------------------------------------
    def run_fixed(self, data: mujoco.MjData, ctrl_units: np.ndarray, mm_per_unit: float) -> int:
        """One period of the command loop: the spools move toward ``ctrl_units`` (after the
        latency) with the servos' first-order lag, chunk by chunk; returns physics steps."""
        st = self.state
        if st.spools is None:  # the first step: the spools where the grasp left them
            st.spools = data.ctrl * 1000.0 / mm_per_unit
            st.pending = st.spools.copy()
        chunk, n_total, latency, alpha = self.cfg.physics.settle_chunk, self._period_steps, self._latency_steps, self._alpha
        n = 0
        while n < n_total:
            goal = st.pending if n < latency else ctrl_units
            assert goal is not None
            st.spools = st.spools + alpha * (goal - st.spools)
            data.ctrl[:] = st.spools * mm_per_unit / 1000.0
            mujoco.mj_step(self.model, data, nstep=chunk)
            n += chunk
        st.pending = ctrl_units.copy()
        return n

    # -- after the physics of a step -----------------------------------------------------------
    def after_step(self, data: mujoco.MjData, duration_s: float, moved_mm: np.ndarray) -> None:
        """Creep and hunting once the step's physics is done; the motion a slip follows."""
        cfg, st = self.cfg, self.state
        if np.linalg.norm(moved_mm[:2]) > 1e-6:
            st.last_motion = moved_mm.copy()
        if self._on["creep"]:
            cr = cfg.effects.creep
            mm = cr.rate_mm_per_min / 60.0 * duration_s * np.abs(data.actuator_force) / REFERENCE_TENSION_N
            st.creep_units = st.creep_units + mm / cfg.actuator.mm_per_unit
            if cr.hunting_units > 0:
                st.creep_units = st.creep_units + cr.hunting_units * self.rng.standard_normal(CONTROLS)

    def sense(self, z: np.ndarray) -> np.ndarray:
        """The measured POM with a real camera's noise added (effect 8)."""
        if not self._on["sensing"]:
            return z
        se, st = self.cfg.effects.sensing, self.state
        if se.wander_mm > 0:
            a = math.exp(-1.0 / se.wander_steps)
            st.wander = a * st.wander + se.wander_mm * math.sqrt(1 - a * a) * self.rng.standard_normal(3)
        return z + st.wander + se.white_mm * self.rng.standard_normal(3)

    # -- snapshots -----------------------------------------------------------------------------
    def snapshot(self) -> RealismState:
        st = self.state
        return RealismState(st.creep_units.copy(), None if st.spools is None else st.spools.copy(),
                            None if st.pending is None else st.pending.copy(), st.wander.copy(),
                            st.last_motion.copy(), dict(self.rng.bit_generator.state))

    def restore(self, saved: RealismState) -> None:
        def cp(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a.copy()
        self.state = RealismState(saved.creep_units.copy(), cp(saved.spools), cp(saved.pending), saved.wander.copy(),
                                  saved.last_motion.copy(), {})
        self.rng.bit_generator.state = saved.rng_state
