"""The Plant interface shared by every backend (simulated Model O, real Model O).

Units: positions in mm in the camera frame (x, y in the plane the object moves in, z up toward
the camera); controls in action units (see docs/units.md), an increment of the actuator targets.
The loop only ever talks to this interface; it never asks which backend it has.
"""

from __future__ import annotations

import dataclasses
from typing import Protocol, runtime_checkable

import numpy as np


class PlantFault(Exception):
    """The plant cannot go on (hardware fault, lost tracking, lost grasp). Not a user error."""


class GraspLost(PlantFault):
    """A finger lost contact with the object (or the object left the hand)."""


@dataclasses.dataclass(frozen=True)
class Observation:
    """What the plant reports after a step (or on ``observe``).

    z: measured POM (3,), mm -- what the algorithms see.
    z_true: the true POM (3,), mm, when the backend knows it (simulation), else None. Kept apart
        from ``z``; used only for evaluation and logs.
    targets: actuator targets after the step (C,), action units, after clipping and quantization.
    requested: the increment asked for (C,); applied: the increment actually applied (C,).
    """

    z: np.ndarray
    z_true: np.ndarray | None
    targets: np.ndarray
    requested: np.ndarray | None = None
    applied: np.ndarray | None = None

    @property
    def clipped(self) -> bool:
        if self.requested is None or self.applied is None:
            return False
        return bool(np.any(np.abs(self.requested - self.applied) > 1e-9 + 1e-6 * np.abs(self.requested)))


@dataclasses.dataclass(frozen=True)
class PlantStatus:
    """A snapshot for humans and logs.

    targets, lower, upper: actuator targets and their allowed range (C,), action units.
    loads: tendon force (sim, N) or servo load (hardware, fraction of the current limit), (C,).
    load_units: 'N' or 'fraction'. grasp_held: both fingers touch the object.
    """

    targets: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    loads: np.ndarray
    load_units: str
    grasp_held: bool
    detail: dict = dataclasses.field(default_factory=dict)


@runtime_checkable
class Plant(Protocol):
    """One interface for every backend. Use as a context manager: ``close`` always runs."""

    backend: str       # "sim" or "hardware"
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

    def status(self) -> PlantStatus: ...

    def close(self) -> None: ...

    def __enter__(self) -> "Plant": ...

    def __exit__(self, *exc) -> None: ...


class PlantBase:
    """Context-manager plumbing for plants: ``close`` on every exit path."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def headroom(self) -> tuple[np.ndarray, np.ndarray]:
        """The allowed increment (lo, hi), (C,) each: how far each target may still move."""
        lower, upper = self.bounds()  # type: ignore[attr-defined]
        targets = self.status().targets  # type: ignore[attr-defined]
        return lower - targets, upper - targets
