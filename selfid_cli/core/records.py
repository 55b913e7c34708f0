"""What the loop reports as it runs: plain records handed to a sink (a callable).

The sink decides what to do with them (the MCAP log writes each to its channel; tests collect
them in a list). ``t`` counts executed actions from 0 over the whole run, all phases together.
Positions in mm, controls in action units.
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Callable

import numpy as np


class Phase(enum.StrEnum):
    """Why an action was executed."""

    EXPLORE = "explore"   # an initial exploratory action (Alg. 2)
    ADAPT = "adapt"       # an adapting action of a model update (Alg. 1 line 9)
    MPC = "mpc"           # a control chosen by the MPC (Alg. 3)
    SCRIPT = "script"     # a scripted step (`hardware characterize`), none of the algorithm's


class RunStatus(enum.StrEnum):
    """How a run ended (or that it is still going). The one vocabulary of loop, app, session,
    sweep, log and report."""

    RUNNING = "running"
    FINISHED = "finished"          # explored, or every keypoint reached
    STEP_BUDGET = "step_budget"    # a keypoint not reached within loop.max_steps_per_keypoint
    GRASP_LOST = "grasp_lost"
    GRASP_WEAK = "grasp_weak"      # stopped with the object held: the grasp margin fell below its floor
    FAULT = "fault"                # the plant could not go on (hardware error, tag lost, ...)
    INTERRUPTED = "interrupted"    # Ctrl-C, SIGTERM, SIGHUP
    FAILED = "failed"              # an error before or outside the algorithm (setup, files)
    CRASHED = "crashed"            # found 'running' with its process gone (SIGKILL, power)

    @property
    def completed(self) -> bool:
        """Ran to an outcome of the algorithm (a sweep does not run such a cell again)."""
        return self in (RunStatus.FINISHED, RunStatus.STEP_BUDGET, RunStatus.GRASP_LOST, RunStatus.GRASP_WEAK,
                        RunStatus.FAULT)


class EventKind(enum.StrEnum):
    EXPLORE_STARTED = "explore_started"
    MODEL_FITTED = "model_fitted"
    EXPLORE_FINISHED = "explore_finished"
    TRACE_STARTED = "trace_started"
    KEYPOINT_REACHED = "keypoint_reached"
    WAYPOINT_RECORDED = "waypoint_recorded"  # waypoints mode: a keypoint's final error, recorded
    UPDATE_TRIGGERED = "update_triggered"
    TRACE_FINISHED = "trace_finished"
    TRACE_FAILED = "trace_failed"
    SCRIPT_PART = "script_part"              # `hardware characterize`: the part of its script that begins
    INTERRUPTED = "interrupted"
    DATASET_RECOVERED = "dataset_recovered"  # points of runs that never saved, back from the journal
    PLANT_EVENT = "plant_event"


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
    the POM after the step, the manipulation error (Eq. 7, plane) measured and true, and the
    threshold gamma it is compared with (Alg. 1 line 8)."""

    t: int
    keypoint_index: int
    keypoint: np.ndarray
    waypoint: np.ndarray
    j_star: int
    error: float
    error_true: float | None
    gamma: float | None = None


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
    """Something that happened, with what a reader needs to know about it in ``data``."""

    t: int
    kind: EventKind
    message: str
    data: dict


Record = ControlRecord | ObservationRecord | ReferenceRecord | PlanRecord | EventRecord
Sink = Callable[[Record], None]


def null_sink(record: Record) -> None:
    """A sink that drops everything."""
