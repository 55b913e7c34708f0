"""HardwarePlant: the real Model O as a Plant (Dynamixel servos + camera + AprilTag).

Controls: u (C,) in action units, one per control (the Model O: 0 the two coupled fingers, 1 the
thumb; C is the configuration's, ``servos.control_count``).
A control's target is in action units from the open end of its travel; one unit is
``servos.degrees_per_unit`` degrees of servo rotation. Each motor turns by the same number of
units as its control, from its own start position: with ``start: present`` every motor keeps
where it is (the two fingers may differ), with ``start: close`` the fingers are driven to the
same amount first. A motor's position in units becomes an amount a in [0, 1] of its calibrated
travel and a goal in ticks, as the lab's driver does: goal = max_position * (min + a (max - min)),
mirrored for direction -1.

Safety, on every step: the increment is clipped to ``max_step_units`` and the target to the
range every motor of the control can reach (the clipped command is what is reported and
logged), so no goal leaves a motor's calibrated travel and no motor moves more than
``max_step_units`` per step; ``bus.write_goals`` refuses any goal outside the travel as a second
line of defence (in current-based position mode the servos' own position limits do not apply).
After the motion settles the hardware error status is read; any error stops the run.

The tag must move with the servos (``motion.MotionWatch``), the tracker's ``motion_floor_mm`` (4
standard deviations of its measured noise, robustly, at least ``tracker.min_motion_mm``) telling
whether it has moved: from the first observation of a run until the tag first moves, the
controls' applied motion is summed, and at ``tracker.motion_check_units`` of it the run stops
(the tag is stuck to the table or the palm, or the object is not held); after that,
``tracker.motion_check_actions`` actions in a row that should each have moved the tag well past
the floor (its own measured motion per unit of action) while it did not stop the run (a tag come
loose, an object pinned or dropped). (A frozen camera is caught before, by the tracker:
identical frames.)

Torque is released on every exit path: ``close`` (normal end, errors, Ctrl-C through the
context manager), SIGTERM and SIGHUP (``signals.Terminated``, exit 128 + signal, while the plant is open) and
interpreter exit (atexit). Stop signals are handled by a flag (``selfid_cli.runs.signals``): the first
raises, later ones are ignored, and none interrupts ``close``, which releases every servo (each
tried twice, whatever is raised), frees a port left busy by an interrupted transaction, and ends
with a broadcast torque-off.
"""

from __future__ import annotations

import atexit
import contextlib
import sys
import time

import numpy as np

from selfid_cli.core.plant import GraspWeak, Observation, PlantBase, PlantFault, PlantStatus
from selfid_cli.plants.hardware.bus import DynamixelBus
from selfid_cli.plants.hardware.camera import FrameSource, open_source
from selfid_cli.plants.hardware.config import HardwareConfig, MotorConfig
from selfid_cli.plants.hardware.motion import MotionWatch
from selfid_cli.plants.hardware.tracker import TagTracker
from selfid_cli.runs import signals

_OPEN: set[HardwarePlant] = set()  # strong references: an unclosed plant is still released at exit


def _release_all() -> None:
    for plant in list(_OPEN):
        plant.close()


atexit.register(_release_all)


def torque_warning(failures: list[str]) -> str:
    """The line for servos whose torque-off was not confirmed: they may still be holding."""
    return ("selfid: warning: torque release not confirmed: " + "; ".join(failures) + " -- that servo may still be "
            "torqued and holding its position: switch the hand's 12 V supply off before touching it, then check the "
            "servo's cable and connector")


class HardwarePlant(PlantBase):

    def __init__(self, cfg: HardwareConfig, bus: DynamixelBus | None = None, source: FrameSource | None = None):
        self.control_dim = cfg.servos.control_count
        self.cfg = cfg
        self.bus = bus or DynamixelBus(cfg.servos)
        self.source: FrameSource | None = None
        self._closed = False
        self._guard = contextlib.ExitStack()
        table = self.bus.table
        sc = cfg.servos
        self.motors: list[MotorConfig] = list(sc.motors)
        # amount of travel per action unit, for each motor
        self._per_unit = {m.id: sc.degrees_per_unit / 360.0 * table.ticks_per_rev / (table.max_position * (m.max - m.min))
                          for m in self.motors}
        self._offset = {m.id: 0.0 for m in self.motors}     # motor position - control target, units
        self._hold = {m.id: m.hold for m in self.motors if m.control is None}
        self._targets = np.zeros(self.control_dim)
        self._last_state: dict = {}
        self._update_bounds()
        self._motion = MotionWatch(cfg.tracker.motion_check_units, cfg.tracker.motion_check_actions)
        try:
            self._guard.enter_context(signals.guard())  # stop signals by a flag while the plant is open
            self.bus.open()
            _OPEN.add(self)
            self.bus.check()
            self.bus.configure({m.id: self._limits(m) for m in self.motors})
            present = {i: s[0] for i, s in self.bus.read_state().items()}
            self._adopt(present, keep_offsets=(sc.start == "present"))
            self._torque_on(present, self.goals_for(self._targets))
            self.source = source or open_source(cfg.camera)
            self.tracker = TagTracker(cfg.tracker, cfg.camera, self.source)
            self._start_grasp()
        except BaseException:
            self.close()
            raise

    # -- units --------------------------------------------------------------------------------
    def _limits(self, m: MotorConfig) -> tuple[int, int]:
        """Lowest and highest goal (ticks) of motor m: its calibrated travel."""
        mp = self.bus.table.max_position
        a, b = int(round(mp * m.min)), int(round(mp * m.max))
        if m.direction == -1:
            a, b = mp - b, mp - a
        return a, b

    def _goal(self, m: MotorConfig, amount: float) -> int:
        amount = float(np.clip(amount, 0.0, 1.0))
        mp = self.bus.table.max_position
        frac = m.min + amount * (m.max - m.min)
        if m.direction == -1:
            frac = 1.0 - frac
        lo, hi = self._limits(m)
        return int(np.clip(round(mp * frac), lo, hi))

    def _amount(self, m: MotorConfig, ticks: int) -> float:
        frac = ticks / self.bus.table.max_position
        if m.direction == -1:
            frac = 1.0 - frac
        return float(np.clip((frac - m.min) / (m.max - m.min), 0.0, 1.0))

    def goals_for(self, targets: np.ndarray) -> dict[int, int]:
        """Goal positions (ticks) of every motor for control targets (action units)."""
        out = {}
        for m in self.motors:
            if m.control is None:
                amount = self._hold[m.id]
            else:
                amount = (targets[m.control] + self._offset[m.id]) * self._per_unit[m.id]
            out[m.id] = self._goal(m, amount)
        return out

    def _adopt(self, ticks: dict[int, int], keep_offsets: bool) -> None:
        """Take the present positions as the current state: each control's target is the mean of
        its motors (in units); with ``keep_offsets`` every motor keeps its own position, else
        the fingers of a control will share one amount. Held motors keep where they are."""
        units = {m.id: self._amount(m, ticks[m.id]) / self._per_unit[m.id] for m in self.motors if m.control is not None}
        for c in range(self.control_dim):
            ids = [m.id for m in self.motors if m.control == c]
            self._targets[c] = float(np.mean([units[i] for i in ids]))
            for i in ids:
                self._offset[i] = units[i] - self._targets[c] if keep_offsets else 0.0
        for m in self.motors:
            if m.control is None and keep_offsets:
                self._hold[m.id] = self._amount(m, ticks[m.id])
        self._update_bounds()
        self._targets = np.clip(self._targets, self._lower, self._upper)

    def _update_bounds(self) -> None:
        """The target range of each control: every one of its motors stays within its travel."""
        lo, hi = np.zeros(self.control_dim), np.zeros(self.control_dim)
        for c in range(self.control_dim):
            ms = [m for m in self.motors if m.control == c]
            lo[c] = max(-self._offset[m.id] for m in ms)
            hi[c] = min(1.0 / self._per_unit[m.id] - self._offset[m.id] for m in ms)
        self._lower, self._upper = lo, hi

    # -- torque on ----------------------------------------------------------------------------
    def _outside(self, present: dict[int, int]) -> dict[int, tuple[int, int, int]]:
        """The motors further than a degree outside their calibrated travel: id -> (position, lo, hi)."""
        table = self.bus.table
        slack = table.ticks_per_rev / 360.0
        out = {}
        for m in self.motors:
            lo, hi = self._limits(m)
            if not lo - slack <= present[m.id] <= hi + slack:
                out[m.id] = (present[m.id], lo, hi)
        return out

    def _torque_on(self, present: dict[int, int], goals: dict[int, int]) -> None:
        """Torque on, every goal where its servo is -- except for a servo found outside its travel
        (moved by hand with torque off, or a ``start: present`` grasp closed too far): its goal is
        the travel's end, so it is warned about and brought there at ``approach_rpm`` before the
        plant is handed over, not at the servo's full speed."""
        sc = self.cfg.servos
        far = self._outside(present)
        for i, (pos, lo, hi) in far.items():
            role = next(m.role for m in self.motors if m.id == i)
            print(f"selfid: warning: servo {i} ({role}) is at {pos}, outside its calibrated travel {lo}..{hi}: "
                  f"bringing it to {goals[i]} slowly ({sc.approach_rpm:g} rev/min)", file=sys.stderr)
        if far:
            self.bus.set_speed(list(far), sc.approach_rpm)
        self.bus.torque_on(goals)
        if not far:
            return
        ticks_per_s = sc.approach_rpm / 60.0 * self.bus.table.ticks_per_rev
        longest = max(abs(pos - goals[i]) for i, (pos, _, _) in far.items())
        self._settle(1.0 + 2.0 * longest / ticks_per_s)  # twice the time the move takes, and a second
        self._check_errors()
        slack = self.bus.table.ticks_per_rev / 360.0
        for i in far:
            now = self._last_state[i][0]
            if abs(now - goals[i]) > slack:
                raise PlantFault(f"servo {i} did not come back into its calibrated travel: at {now}, on its way to "
                                 f"{goals[i]} (blocked? check the finger; torque released)")
        self.bus.set_speed(list(far), sc.profile_velocity_rpm)

    # -- motion -------------------------------------------------------------------------------
    def _move_to(self, targets: np.ndarray, timeout: float) -> None:
        with self.bus.step():  # the step's transactions share one retry budget
            self._move(targets, timeout)

    def _move(self, targets: np.ndarray, timeout: float) -> None:
        goals = self.goals_for(targets)
        self.bus.write_goals(goals, {m.id: self._limits(m) for m in self.motors})
        self._settle(timeout)
        self._check_errors()

    def _check_errors(self) -> None:
        errors = self.bus.hardware_errors()
        if errors:
            detail = "; ".join(f"servo {i}: {', '.join(e)}" for i, e in errors.items())
            raise PlantFault(f"hardware error: {detail} (torque released; check the hand before going on)")

    def _settle(self, timeout: float) -> None:
        """Wait until every servo has finished its motion profile and stopped (or ``timeout``)."""
        sc = self.cfg.servos
        t0 = time.monotonic()
        while True:
            time.sleep(sc.poll_interval_s)
            state = self.bus.read_state()
            self._last_state = state
            if not any(s[2] for s in state.values()):
                return
            if time.monotonic() - t0 > timeout:
                return  # still creeping: observe anyway, the step is as settled as it gets

    def _start_grasp(self) -> None:
        sc = self.cfg.servos
        if sc.start == "close":
            self._targets = np.clip(np.asarray(sc.start_units, dtype=float), self._lower, self._upper)
            self._move_to(self._targets, max(sc.close_time_s, sc.settle_timeout_s))

    # -- Plant interface ----------------------------------------------------------------------
    def observe(self) -> Observation:
        z = self.tracker.pom()
        self._watch_motion(z)
        return Observation(z=z, z_true=None, targets=self._targets.copy())

    def _watch_motion(self, z: np.ndarray) -> None:
        """Stop a run whose tag does not move with the servos (``MotionWatch``)."""
        problem = self._motion.see(z[:2], self.tracker.motion_floor_mm())
        if problem is not None:
            raise PlantFault(problem)

    def execute(self, u: np.ndarray) -> Observation:
        if self._closed:
            raise PlantFault("the hardware plant is closed")
        u = np.asarray(u, dtype=float)
        if u.shape != self._targets.shape:
            raise PlantFault(f"a control of shape {list(u.shape)} for a hand of {self._targets.size} controls")
        if not np.all(np.isfinite(u)):
            raise PlantFault(f"refusing a non-finite control {u.tolist()}")
        step = np.clip(u, -self.cfg.servos.max_step_units, self.cfg.servos.max_step_units)
        new = np.clip(self._targets + step, self._lower, self._upper)
        applied = new - self._targets
        self._targets = new
        self._motion.moved(applied)
        self._move_to(new, self.cfg.servos.settle_timeout_s)
        self._check_margin()
        obs = self.observe()  # fresh frames, taken after the motion settled
        return Observation(z=obs.z, z_true=None, targets=new.copy(), requested=u, applied=applied)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self._lower.copy(), self._upper.copy()

    def headroom(self) -> tuple[np.ndarray, np.ndarray]:
        lim = self.cfg.servos.max_step_units
        return np.maximum(self._lower - self._targets, -lim), np.minimum(self._upper - self._targets, lim)

    def _loads(self, state: dict) -> np.ndarray:
        """The load of each control: its most loaded servo, fraction of the force limit (C,)."""
        loads = np.zeros(self.control_dim)
        for c in range(self.control_dim):
            vals = [self.bus.load_fraction(state[m.id][1]) for m in self.motors if m.control == c and m.id in state]
            loads[c] = max(vals) if vals else 0.0
        return loads

    def _check_margin(self) -> None:
        """The grasp margin on the hand: the smaller control's servo load after the step."""
        floor = self.cfg.servos.grasp_floor
        if floor <= 0 or not self._last_state:
            return
        margin = float(self._loads(self._last_state).min())
        if margin < floor:
            raise GraspWeak(f"the grasp margin (servo load) fell to {margin:.3f} of the force limit, below its floor "
                            f"of {floor:g} (servos.grasp_floor): stopped there, before the grasp is lost")

    def status(self) -> PlantStatus:
        state = self._last_state or self.bus.read_state()
        loads = self._loads(state)
        return PlantStatus(targets=self._targets.copy(), lower=self._lower.copy(), upper=self._upper.copy(),
                           loads=loads, load_units="fraction", grasp_held=bool(np.all(loads > 0.05)),
                           grasp_margin=float(loads.min()), detail={"positions": {i: s[0] for i, s in state.items()}})

    def close(self) -> None:
        """Release torque on every servo, close the port and the camera. Safe to call twice.

        A critical section (``selfid_cli.runs.signals``): no stop signal cuts the release short, the
        first one that arrives meanwhile is raised once the servos are released, later ones are
        ignored. If the release fails the plant stays registered and atexit tries again.
        """
        if self._closed:
            return
        try:
            with signals.critical():
                failures = self.bus.torque_off()
                if failures:  # reported, never raised: closing must go on
                    print(torque_warning(failures), file=sys.stderr)
                released = not failures or self.bus.port is None
                self._closed = True
                try:
                    self.bus.close_port()
                    if self.source is not None:
                        self.source.close()
                finally:
                    if released:
                        _OPEN.discard(self)
        finally:
            self._guard.close()  # the signals as before the plant was opened
