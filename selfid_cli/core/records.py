"""What the loop reports as it runs: plain records handed to a sink (a callable).

The sink decides what to do with them (the MCAP log writes each to its channel; tests collect
them in a list). ``t`` counts executed actions from 0 over the whole run, all phases together.
Positions in mm, controls in action units.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Literal

import numpy as np

Phase = Literal["explore", "adapt", "mpc"]


@dataclasses.dataclass(frozen=True)
class ControlRecord:
    """One executed action: the requested control, what was applied after clipping, the targets."""

    t: int
    phase: Phase
    u: np.ndarray
    applied: np.ndarray
    targets: np.ndarray
    clipped: bool


@dataclasses.dataclass(frozen=True)
class ObservationRecord:
    """A POM observation: t is the number of actions executed before it (0 = the start)."""

    t: int
    z: np.ndarray
    z_true: np.ndarray | None


@dataclasses.dataclass(frozen=True)
class ReferenceRecord:
    """The reference at an MPC step: keypoint i (1-based, x_i), its segment's nearest waypoint to
    the POM after the step, and the manipulation error (Eq. 7, plane) measured and true."""

    t: int
    keypoint_index: int
    keypoint: np.ndarray
    waypoint: np.ndarray
    j_star: int
    error: float
    error_true: float | None


@dataclasses.dataclass(frozen=True)
class PlanRecord:
    """The MPC's choice at step t: the best rollout (L+1, D) and optionally all of them (Q, L+1, D)."""

    t: int
    best: np.ndarray
    cost: float
    horizon: int
    rollouts: np.ndarray | None


@dataclasses.dataclass(frozen=True)
class EventRecord:
    """Something that happened: kind is one of run_started, model_fitted, update_triggered,
    keypoint_reached, trace_finished, trace_failed, explore_finished, interrupted."""

    t: int
    kind: str
    message: str
    data: dict


Record = ControlRecord | ObservationRecord | ReferenceRecord | PlanRecord | EventRecord
Sink = Callable[[Record], None]


def null_sink(record: Record) -> None:
    """A sink that drops everything."""
