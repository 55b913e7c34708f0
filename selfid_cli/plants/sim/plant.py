"""SimPlant: the simulated Model O as a Plant.

Quasi-static steps: an action adds u (action units) to the servo targets, which are clipped to
their range and quantized to servo ticks; MuJoCo then runs until every joint velocity is below
``physics.settle_velocity`` (checked every ``settle_chunk`` steps, capped at ``max_settle_steps``).
The measured POM is the true one plus Gaussian noise from the plant's own seeded Generator; the
true POM is reported beside it and never used by the algorithms.

With ``sim.profile: hardware`` the real hand's difficulties apply, each effect on its own switch
(``sim.effects``, selfid_cli/plants/sim/profile.py): the POM measured by a rendered camera and the
real tag tracker, in the frame of a camera mounted a little off (both reported in that frame);
servo backlash and deadband on the spools; tendon and joint friction; a new grasp every run;
steps that end as on the hand (``step_end``: when no servo would report Moving, then the
camera's frames, instead of at rest); and scripted events (``sim.events``: bumps, friction and
spring changes) at given steps.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from selfid_cli.core.plant import GraspLost, GraspWeak, Observation, PlantBase, PlantFault, PlantStatus
from selfid_cli.plants.sim import grasp
from selfid_cli.plants.sim.config import CONTROLS, SimConfig
from selfid_cli.plants.sim.mjcf import build_mjcf
from selfid_cli.plants.sim.objects import ObjectConfig
from selfid_cli.plants.sim.profile import EFFECT_NAMES, Event
from selfid_cli.plants.sim.realism import Realism, RealismState
from selfid_cli.plants.sim.servo import ServoPlay

if TYPE_CHECKING:  # the camera (and the tag tracker it runs) is imported only by a plant that has one
    from selfid_cli.plants.sim.camera import Rig, SimCamera

FINGER_NAMES = ("finger A (the two coupled fingers)", "finger B (the thumb)")


@dataclasses.dataclass
class SimState:
    """A snapshot of the simulation (for workspace scans that explore and come back)."""

    data: mujoco.MjData
    targets: np.ndarray
    spools: np.ndarray | None
    steps: int
    realism: RealismState | None = None


class SimPlant(PlantBase):
    """The planar Model O in MuJoCo holding one object.

    ``seed`` seeds this run's randomness (measurement noise, camera noise, the grasp);
    ``session_seed`` the session's (where the camera hangs: it does not move between runs)."""

    control_dim = CONTROLS

    def __init__(self, cfg: SimConfig, obj: ObjectConfig, seed: int | np.random.SeedSequence = 0,
                 session_seed: int = 0):
        self.cfg = cfg
        self.obj = obj
        ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        self._rng = np.random.default_rng(ss)  # the measurement noise (the ideal profile's only randomness)
        grasp_ss, camera_ss = ss.spawn(2)
        placement, preload = (0.0, 0.0, 0.0), cfg.grasp.preload_units
        if cfg.on("regrasp"):
            g, re = np.random.default_rng(grasp_ss), cfg.effects.regrasp
            placement = (float(g.uniform(-re.offset_mm, re.offset_mm)), float(g.uniform(-re.offset_mm, re.offset_mm)),
                         math.radians(g.uniform(-re.angle_deg, re.angle_deg)))
            preload = max(0.0, preload + float(g.uniform(-re.preload_units, re.preload_units)))
        self.placement = placement
        self.xml = build_mjcf(cfg, obj, placement)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._obj_body = m.body("object").id
        self._finger_bodies = (
            {m.body("A1").id, m.body("A2").id},
            {m.body("B1").id, m.body("B2").id},
        )
        self._pom_site = m.site("pom").id
        self._qvel_tol = cfg.physics.settle_velocity
        # step_end: a servo reports Moving above this tendon speed, m/s (1 rev/min = 6 deg/s of spool)
        self._moving_m_s = cfg.effects.step_end.moving_threshold_rpm * 6.0 * cfg.actuator.mm_per_unit / 1000.0
        self._lower = np.zeros(CONTROLS)
        self._upper = np.full(2, cfg.actuator.target_max_units)
        self._targets = np.zeros(CONTROLS)
        self._force6 = np.zeros(6)
        self.last_settle_steps = 0
        self._steps = 0
        self._events: dict[int, list[Event]] = {}
        for ev in cfg.events:
            self._events.setdefault(ev.at_step, []).append(ev)
        # effects 8-11 and fixed stepping: their own stream, spawned only when they apply
        self._real = Realism(cfg, self.model, self._obj_body, np.random.SeedSequence(ss.entropy, spawn_key=(*ss.spawn_key, 0x2EA1))) if Realism.applies(cfg) else None
        self._spool_goal = np.zeros(CONTROLS)
        self._play = (ServoPlay(cfg.effects.servo.backlash_units, cfg.effects.servo.deadband_units)
                      if cfg.on("servo") else None)
        self.grasp_reused = False  # was the start grasp copied from this process's memo (grasp.py)?
        self._start_grasp(preload, grasp.grasp_key(self.xml, cfg, obj, placement, preload,
                                                   grasp_ss if cfg.on("regrasp") else None))
        self._rig: Rig | None = None
        self._camera: SimCamera | None = None
        if cfg.on("camera") or cfg.on("calibration"):
            # the camera hangs over where objects are handed in, mounted as this session's rig is
            from selfid_cli.plants.sim.camera import Rig, SimCamera
            place_y = obj.place_y_mm if obj.place_y_mm is not None else cfg.hand.grasp_y_mm
            over = np.array([0.0, place_y, obj.tag.height_mm])
            cal = cfg.effects.calibration if cfg.on("calibration") else None
            rig_rng = np.random.default_rng(np.random.SeedSequence([session_seed, 0x5E55]))
            self._rig = Rig.draw(over, cfg.effects.camera.distance_mm, cal, rig_rng)
        if cfg.on("camera"):
            assert self._rig is not None
            self._camera = SimCamera(cfg.effects.camera, self._rig, np.random.default_rng(camera_ss))

    # -- physics ------------------------------------------------------------------------------
    def _apply_targets(self) -> None:
        act = self.cfg.actuator
        t = self._targets
        if act.ticks_per_rev:
            t = np.round(t / act.units_per_tick) * act.units_per_tick
        if self._play is not None:  # where the spools end up: behind their targets on reversals
            t = self._play(t)
        if self._real is not None:  # the tendons' creep; fixed stepping moves the spools there itself
            t = self._spool_goal = t - self._real.spool_offset()
        self.data.ctrl[:] = t * act.mm_per_unit / 1000.0

    def _settle(self, cap: int | None = None) -> int:
        ph = self.cfg.physics
        cap = ph.max_settle_steps if cap is None else cap
        n = 0
        m, d = self.model, self.data
        qvel = d.qvel  # a view of the data's velocities (mj_step writes them in place)
        speed = np.empty_like(qvel)
        while n < cap:
            mujoco.mj_step(m, d, nstep=ph.settle_chunk)
            n += ph.settle_chunk
            if np.abs(qvel, out=speed).max() < self._qvel_tol:  # np.max(np.abs(.)) without its Python layer
                break
        self.last_settle_steps = n
        return n

    def _settle_as_the_hand(self, applied: np.ndarray) -> int:
        """The step_end effect: physics until the servos would report not moving -- every tendon
        slower than the Moving Threshold, and the motion profile's time for the largest target
        change gone -- then the camera's frames (configs/sim.yaml, effects.step_end)."""
        se, ph = self.cfg.effects.step_end, self.cfg.physics
        m, d = self.model, self.data
        profile = float(np.max(np.abs(applied))) / (se.profile_velocity_rpm * 6.0)  # s (1 rev/min = 6 deg/s)
        moving = self._moving_m_s
        n = 0
        while n < ph.max_settle_steps:
            mujoco.mj_step(m, d, nstep=ph.settle_chunk)
            n += ph.settle_chunk
            if n * ph.timestep_s >= profile and np.max(np.abs(d.actuator_velocity)) < moving:
                break
        frames = int(round(se.frames_ms / 1000.0 / ph.timestep_s))
        if frames:
            mujoco.mj_step(m, d, nstep=frames)
        self.last_settle_steps = n + frames
        return n + frames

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

    def _start_grasp(self, preload_units: float, key: str) -> None:
        """The start grasp: settled here, or copied from this process's memo of grasps settled
        with the same key (grasp.py; bit-identical)."""
        memo = grasp.MEMO if grasp.enabled() else None
        kept = memo.get(key) if memo is not None else None
        if kept is None:
            self._grasp(preload_units)
            if memo is not None:
                data = mujoco.MjData(self.model)
                mujoco.mj_copyData(data, self.model, self.data)
                spools = None if self._play is None or self._play.y is None else self._play.y.copy()
                memo.put(key, grasp.Settled(data, self._targets.copy(), spools, self.last_settle_steps))
            return
        mujoco.mj_copyData(self.data, self.model, kept.data)
        self._targets = kept.targets.copy()
        if self._play is not None:
            self._play.y = None if kept.spools is None else kept.spools.copy()
        self.last_settle_steps = kept.settle_steps
        self.grasp_reused = True

    def _grasp(self, preload_units: float) -> None:
        """Close each finger until it touches the held object, squeeze by ``preload_units``, let
        go (deterministic for a given placement and squeeze)."""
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
        self._targets = np.minimum(self._targets + preload_units, self._upper)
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

    def contact_forces(self) -> np.ndarray:
        """The normal force each finger (A, the thumb) presses on the object with, N (2,)."""
        m, d = self.model, self.data
        out = np.zeros(CONTROLS)
        for i in range(d.ncon):
            c = d.contact[i]
            b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
            other = b2 if b1 == self._obj_body else b1 if b2 == self._obj_body else None
            for k in (0, 1):
                if other is not None and other in self._finger_bodies[k]:
                    mujoco.mj_contactForce(m, d, i, self._force6)
                    out[k] += self._force6[0]
        return out

    def grasp_margin(self) -> float:
        """The grasp margin: the smaller finger's contact force on the object, N. It falls
        smoothly to 0 as the fingers open, before the grasp is lost."""
        return float(self.contact_forces().min())

    def _check_margin(self) -> None:
        floor = self.cfg.grasp.margin_floor_N
        margin = self.grasp_margin()
        if floor > 0 and margin < floor:
            raise GraspWeak(f"the grasp margin fell to {margin:.2f} N, below its floor of {floor:g} N "
                            f"(sim.grasp.margin_floor_N): stopped with {self.obj.name!r} still held")

    # -- Plant interface ----------------------------------------------------------------------
    def pom_world(self) -> np.ndarray:
        """The POM (3,) in the world (hand) frame, mm."""
        return self.data.site_xpos[self._pom_site] * 1000.0

    def true_pom(self) -> np.ndarray:
        """The true POM (3,), mm, in the frame the POM is measured in (the camera's, if any)."""
        world = self.pom_world().copy()
        return world if self._rig is None else self._rig.to_camera(world)

    def object_yaw(self) -> float:
        """The object's rotation about the vertical, rad."""
        R = self.data.xmat[self._obj_body].reshape(3, 3)
        return math.atan2(R[1, 0], R[0, 0])

    def observe(self) -> Observation:
        z_true = self.true_pom()
        if self._camera is not None:  # raises PlantFault ('tag lost') as on the real hand
            z = self._camera.measure(self.pom_world(), self.object_yaw())
        else:
            z = z_true + self._rng.normal(0.0, self.cfg.noise.pom_std_mm, size=3)
        if self._real is not None:
            z = self._real.sense(z)
        return Observation(z=z, z_true=z_true, targets=self._targets.copy())

    def execute(self, u: np.ndarray) -> Observation:
        u = np.asarray(u, dtype=float).reshape(self.control_dim)
        if not np.all(np.isfinite(u)):
            raise PlantFault(f"refusing a non-finite control {u.tolist()}")
        new = np.clip(self._targets + u, self._lower, self._upper)
        applied = new - self._targets
        self._targets = new
        if self._real is not None:
            happened_real = self._step_real(applied)
        else:
            self._apply_targets()
            if self.cfg.on("step_end"):
                self._settle_as_the_hand(applied)
            else:
                self._settle()
            happened_real = ()
        self._steps += 1
        happened = happened_real + tuple(self._apply_event(ev) for ev in self._events.get(self._steps, ()))
        self._check_grasp()
        self._check_margin()
        obs = self.observe()
        return dataclasses.replace(obs, requested=u, applied=applied, events=happened)

    def _step_real(self, applied: np.ndarray) -> tuple[str, ...]:
        """A step with effects 8-11 or fixed stepping (realism.py)."""
        real = self._real
        assert real is not None
        before = self.pom_world().copy()
        slip = real.before_step(self.data)
        self._apply_targets()
        if real.fixed:
            self.last_settle_steps = real.run_fixed(self.data, self._spool_goal, self.cfg.actuator.mm_per_unit)
        elif self.cfg.on("step_end"):
            self._settle_as_the_hand(applied)
        else:
            self._settle()
        real.after_step(self.data, self.last_settle_steps * self.cfg.physics.timestep_s, self.pom_world() - before)
        return () if slip is None else (f"during action {self._steps + 1}: {slip}",)

    def _apply_event(self, ev: Event) -> str:
        """A scripted disturbance, then the hand settles (sim.events); returns what it was."""
        m, d = self.model, self.data
        what = f"after action {ev.at_step}: "
        if ev.bump is not None:
            b = ev.bump
            what += f"bump dx {b.dx_mm:g} mm, dy {b.dy_mm:g} mm, dtheta {b.dtheta_deg:g} deg"
            for joint, delta in (("obj_x", ev.bump.dx_mm / 1000.0), ("obj_y", ev.bump.dy_mm / 1000.0),
                                 ("obj_rot", math.radians(ev.bump.dtheta_deg))):
                d.qpos[m.joint(joint).qposadr[0]] += delta
            mujoco.mj_forward(m, d)
        elif ev.friction_scale is not None:
            what += f"object friction x {ev.friction_scale:g}"
            for g in range(m.ngeom):
                if m.geom_bodyid[g] == self._obj_body:
                    m.geom_friction[g, 0] *= ev.friction_scale
        elif ev.spring_scale is not None:
            what += f"finger springs x {ev.spring_scale:g}"
            for name in ("A1", "A2", "B1", "B2"):
                m.jnt_stiffness[m.joint(name).id] *= ev.spring_scale
        self._settle(cap=5 * self.cfg.physics.max_settle_steps)
        return what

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
                           grasp_margin=self.grasp_margin(),
                           detail={"touching": list(touch), "profile": self.cfg.profile, "steps": self._steps,
                                   "effects": [e for e in EFFECT_NAMES if self.cfg.on(e)],
                                   **({"camera_frames": self._camera.frames, "camera_sightings": self._camera.sightings}
                                      if self._camera else {})})

    def close(self) -> None:
        """Nothing to release in simulation."""

    # -- for tools (plant check, workspace scan) ----------------------------------------------
    def snapshot(self) -> SimState:
        d = mujoco.MjData(self.model)
        mujoco.mj_copyData(d, self.model, self.data)
        spools = None if self._play is None or self._play.y is None else self._play.y.copy()
        return SimState(d, self._targets.copy(), spools, self._steps,
                        None if self._real is None else self._real.snapshot())

    def restore(self, state: SimState) -> None:
        mujoco.mj_copyData(self.data, self.model, state.data)
        self._targets = state.targets.copy()
        if self._play is not None:
            self._play.y = None if state.spools is None else state.spools.copy()
        self._steps = state.steps
        if self._real is not None and state.realism is not None:
            self._real.restore(state.realism)
