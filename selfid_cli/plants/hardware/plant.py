"""HardwarePlant: the real Model O as a Plant (Dynamixel servos + camera + AprilTag).

Controls: u (2,) in action units, one per control (0: the two coupled fingers, 1: the thumb).
A control's target is in action units from the open end of its travel; one unit is
``servos.degrees_per_unit`` degrees of servo rotation. For each motor, the target becomes an
amount a in [0, 1] of its calibrated travel and a goal position in ticks, as the lab's driver
does: goal = max_position * (min + a (max - min)), mirrored for direction -1.

Safety, on every step: the increment is clipped to ``max_step_units`` and the target to its
range (the clipped command is what is reported and logged); goals never leave the calibrated
range (the servos' own position limits are set to it too); after the motion settles the
hardware error status is read and any error (overload, overheating, ...) stops the run. Torque
is released on every exit path: ``close`` (normal end, errors, Ctrl-C through the context
manager), SIGTERM (turned into SystemExit while the plant is open) and interpreter exit (atexit).
"""

from __future__ import annotations

import atexit
import signal
import threading
import time
import weakref

import numpy as np

from selfid_cli.plants.base import Observation, PlantBase, PlantFault, PlantStatus
from selfid_cli.plants.hardware.bus import DynamixelBus
from selfid_cli.plants.hardware.camera import FrameSource, open_source
from selfid_cli.plants.hardware.config import HardwareConfig, MotorConfig, load_hardware_config
from selfid_cli.plants.hardware.tracker import TagTracker

_OPEN: "weakref.WeakSet[HardwarePlant]" = weakref.WeakSet()


def _release_all() -> None:
    for plant in list(_OPEN):
        plant.close()


atexit.register(_release_all)


class HardwarePlant(PlantBase):
    backend = "hardware"
    control_dim = 2

    def __init__(self, cfg: HardwareConfig, bus: DynamixelBus | None = None, source: FrameSource | None = None):
        self.cfg = cfg
        self.bus = bus or DynamixelBus(cfg.servos)
        self.source: FrameSource | None = None
        self._closed = False
        self._prev_sigterm = None
        table = self.bus.table
        sc = cfg.servos
        self.motors: list[MotorConfig] = list(sc.motors)
        # amount of travel per action unit, for each motor
        self._per_unit = {m.id: sc.degrees_per_unit / 360.0 * table.ticks_per_rev / (table.max_position * (m.max - m.min))
                          for m in self.motors}
        self._lower = np.zeros(2)
        self._upper = np.array([min(1.0 / self._per_unit[m.id] for m in self.motors if m.control == c) for c in (0, 1)])
        self._targets = np.zeros(2)
        self._last_state: dict = {}
        try:
            self.bus.open()
            _OPEN.add(self)
            self._install_sigterm()
            self.bus.check()
            self.bus.configure({m.id: self._limits(m) for m in self.motors})
            present = {i: s[0] for i, s in self.bus.read_state().items()}
            self._targets = self._targets_from_ticks(present)
            self.bus.torque_on({m.id: int(np.clip(present[m.id], *self._limits(m))) for m in self.motors})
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

    def goals_for(self, targets: np.ndarray) -> dict[int, int]:
        """Goal positions (ticks) of every motor for control targets (action units)."""
        out = {}
        for m in self.motors:
            amount = m.hold if m.control is None else targets[m.control] * self._per_unit[m.id]
            out[m.id] = self._goal(m, amount)
        return out

    def _targets_from_ticks(self, ticks: dict[int, int]) -> np.ndarray:
        """Control targets from present positions (the mean over a control's motors)."""
        mp = self.bus.table.max_position
        t = np.zeros(2)
        for c in (0, 1):
            vals = []
            for m in self.motors:
                if m.control != c:
                    continue
                frac = ticks[m.id] / mp
                if m.direction == -1:
                    frac = 1.0 - frac
                amount = (frac - m.min) / (m.max - m.min)
                vals.append(np.clip(amount, 0.0, 1.0) / self._per_unit[m.id])
            t[c] = float(np.mean(vals))
        return np.clip(t, self._lower, self._upper)

    # -- motion -------------------------------------------------------------------------------
    def _move_to(self, targets: np.ndarray, timeout: float) -> None:
        self.bus.write_goals(self.goals_for(targets))
        self._settle(timeout)
        errors = self.bus.hardware_errors()
        if errors:
            detail = "; ".join(f"servo {i}: {', '.join(e)}" for i, e in errors.items())
            raise PlantFault(f"hardware error: {detail} (torque released; check the hand before going on)")

    def _settle(self, timeout: float) -> None:
        sc = self.cfg.servos
        t0 = time.monotonic()
        time.sleep(sc.poll_interval_s)
        while True:
            state = self.bus.read_state()
            self._last_state = state
            if not any(s[2] for s in state.values()):
                return
            if time.monotonic() - t0 > timeout:
                return  # still creeping: observe anyway, the step is as settled as it gets
            time.sleep(sc.poll_interval_s)

    def _start_grasp(self) -> None:
        sc = self.cfg.servos
        if sc.start == "close":
            self._targets = np.clip(np.asarray(sc.start_units, dtype=float), self._lower, self._upper)
            self._move_to(self._targets, max(sc.close_time_s, sc.settle_timeout_s))

    # -- Plant interface ----------------------------------------------------------------------
    def observe(self) -> Observation:
        z = self.tracker.pom()
        return Observation(z=z, z_true=None, targets=self._targets.copy())

    def execute(self, u: np.ndarray) -> Observation:
        if self._closed:
            raise PlantFault("the hardware plant is closed")
        u = np.asarray(u, dtype=float).reshape(2)
        if not np.all(np.isfinite(u)):
            raise PlantFault(f"refusing a non-finite control {u.tolist()}")
        step = np.clip(u, -self.cfg.servos.max_step_units, self.cfg.servos.max_step_units)
        new = np.clip(self._targets + step, self._lower, self._upper)
        applied = new - self._targets
        self._targets = new
        self._move_to(new, self.cfg.servos.settle_timeout_s)
        obs = self.observe()  # fresh frames, taken after the motion settled
        return Observation(z=obs.z, z_true=None, targets=new.copy(), requested=u, applied=applied)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self._lower.copy(), self._upper.copy()

    def headroom(self) -> tuple[np.ndarray, np.ndarray]:
        lim = self.cfg.servos.max_step_units
        return np.maximum(self._lower - self._targets, -lim), np.minimum(self._upper - self._targets, lim)

    def status(self) -> PlantStatus:
        state = self._last_state or self.bus.read_state()
        loads = np.zeros(2)
        for c in (0, 1):
            vals = [self.bus.load_fraction(state[m.id][1]) for m in self.motors if m.control == c and m.id in state]
            loads[c] = max(vals) if vals else 0.0
        return PlantStatus(targets=self._targets.copy(), lower=self._lower.copy(), upper=self._upper.copy(),
                           loads=loads, load_units="fraction", grasp_held=bool(np.all(loads > 0.05)),
                           detail={"positions": {i: s[0] for i, s in state.items()}, "force_limits_N": None})

    def close(self) -> None:
        """Release torque on every servo, close the port and the camera. Safe to call twice."""
        if self._closed:
            return
        self._closed = True
        try:
            failures = self.bus.torque_off()
            if failures:  # reported, never raised: closing must go on
                import sys
                print("selfid: warning: torque release failed: " + "; ".join(failures), file=sys.stderr)
        finally:
            self.bus.close_port()
            if self.source is not None:
                self.source.close()
            self._restore_sigterm()
            _OPEN.discard(self)

    # -- SIGTERM: make it run the same cleanup as Ctrl-C ----------------------------------------
    def _install_sigterm(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        prev = signal.getsignal(signal.SIGTERM)

        def handler(signum, frame):
            raise SystemExit(128 + signum)
        self._prev_sigterm = prev
        signal.signal(signal.SIGTERM, handler)

    def _restore_sigterm(self) -> None:
        if self._prev_sigterm is not None and threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGTERM, self._prev_sigterm)
            self._prev_sigterm = None


def open_hardware_plant(config: str = "model_o", source: FrameSource | None = None) -> HardwarePlant:
    """The hardware plant of a config name (in configs/) or path."""
    return HardwarePlant(load_hardware_config(config), source=source)
