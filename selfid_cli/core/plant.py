"""The plant port: what the loop and `plant check` need of a hand, whatever hand it is.

Units: positions in mm in the camera frame (x, y in the plane the object moves in, z up toward
the camera); controls in action units, an increment of the actuator targets (one unit is one
degree of servo rotation on the shipped backends, docs/sim.md). The loop only ever talks to
``Plant``; it never asks which backend it has. Backends live in ``selfid_cli.plants`` and are
registered there (``selfid_cli.plants.registry``).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Protocol, runtime_checkable

import numpy as np


class PlantFault(Exception):
    """The plant cannot go on (hardware fault, lost tracking, lost grasp). Not a user error.
    ``status``: how a run it ends is recorded (a RunStatus value)."""

    status = "fault"


class GraspLost(PlantFault):
    """A finger lost contact with the object (or the object left the hand)."""

    status = "grasp_lost"


class GraspWeak(PlantFault):
    """The grasp margin (a finger's contact force on the sim, servo load on the hand) fell below
    its floor: the plant stopped there, the object still held, before the grasp could be lost."""

    status = "grasp_weak"


@dataclasses.dataclass(frozen=True)
class Observation:
    """What the plant reports after a step (or on ``observe``).

    z: measured POM (3,), mm -- what the algorithms see.
    z_true: the true POM (3,), mm, when the backend knows it (simulation), else None. Kept apart
        from ``z``; used only for evaluation and logs.
    targets: actuator targets after the step (C,), action units, after clipping and quantization.
    requested: the increment asked for (C,); applied: the increment actually applied (C,).
    events: what happened to the plant during the step besides the control (e.g. a scripted
        bump in the simulation), one line each; the loop logs each as a ``plant_event``.
    """

    z: np.ndarray
    z_true: np.ndarray | None
    targets: np.ndarray
    requested: np.ndarray | None = None
    applied: np.ndarray | None = None
    events: tuple[str, ...] = ()

    @property
    def clipped(self) -> bool:
        if self.requested is None or self.applied is None:
            return False
        return bool(np.any(np.abs(self.requested - self.applied) > 1e-9 + 1e-6 * np.abs(self.requested)))


@dataclasses.dataclass(frozen=True)
class PlantStatus:
    """A snapshot for humans, logs and `plant check`.

    targets, lower, upper: actuator targets and their allowed range (C,), action units.
    loads: tendon force (sim, N) or servo load (hardware, fraction of the current limit), (C,).
    load_units: 'N' or 'fraction'. grasp_held: both fingers touch the object.
    force_limits: the load at which each actuator saturates, in load_units (C,), if known.
    settle_steps: physics steps the last step took to settle (simulation), if known.
    grasp_margin: how firmly the object is held, in the plant's own units (the sim: the smaller
        finger's contact force, N), if known; the plant stops (GraspWeak) below its floor.
    detail: anything else worth showing (not read by any algorithm).
    """

    targets: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    loads: np.ndarray
    load_units: str
    grasp_held: bool
    force_limits: np.ndarray | None = None
    settle_steps: int | None = None
    grasp_margin: float | None = None
    detail: dict = dataclasses.field(default_factory=dict)


@runtime_checkable
class Plant(Protocol):
    """One interface for every backend. Use as a context manager: ``close`` always runs."""

    control_dim: int   # C

    def observe(self) -> Observation:
        """The POM now, without moving."""
        ...

    def execute(self, u: np.ndarray) -> Observation:
        """Add the increment u (C,) to the actuator targets (clipped to their range), wait until
        the motion settles, observe. Raises GraspLost / PlantFault."""
        ...

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) allowed actuator targets, (C,) each, action units."""
        ...

    def headroom(self) -> tuple[np.ndarray, np.ndarray]:
        """The allowed increment (lo, hi) of the next step, (C,) each, action units."""
        ...

    def status(self) -> PlantStatus: ...

    def close(self) -> None: ...

    def __enter__(self) -> Any: ...

    def __exit__(self, *exc: object) -> None: ...


@runtime_checkable
class Restorable(Protocol):
    """An optional ability: save the whole plant state and come back to it (the simulator).
    `plant check` scans its workspace ray by ray from one start with it."""

    def snapshot(self) -> Any: ...

    def restore(self, state: Any) -> None: ...


class PlantBase:
    """Plumbing for plants: the context manager (``close`` on every exit path) and a default
    ``headroom`` from ``bounds`` and the current targets."""

    def __enter__(self) -> Any:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:  # pragma: no cover - every plant overrides it
        raise NotImplementedError

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - every plant overrides it
        raise NotImplementedError

    def status(self) -> PlantStatus:  # pragma: no cover - every plant overrides it
        raise NotImplementedError

    def headroom(self) -> tuple[np.ndarray, np.ndarray]:
        lower, upper = self.bounds()
        targets = self.status().targets
        return lower - targets, upper - targets
