"""Stop on a point: the waypoints mode of a trace (no I/O, like the rest of the core).

In path mode (Alg. 1) a keypoint counts as reached as soon as the POM comes within alpha of it
and the MPC moves on. In waypoints mode each keypoint is a place to put the object and hold it
there, as in the in-hand manipulation track of the Robotic Grasping and Manipulation
Competition: the MPC keeps stepping on the segment W_i towards x_i until the POM has been within
``tolerance_mm`` of x_i for ``hold_steps`` consecutive MPC steps, or until ``max_steps`` MPC
steps have been spent on that keypoint; then the final error |z - x_i| (plane, mm) is recorded
and the next keypoint starts. A keypoint whose budget ran out is recorded as not settled and the
trace goes on (the competition scores every waypoint at the moment it is recorded).

Model updates (Alg. 1 lines 8-9) work as in path mode: each MPC step's Eq. 7 error on W_i is
compared with gamma.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING

import numpy as np

from selfid_cli.core.params import param, params
from selfid_cli.core.records import EventKind
from selfid_cli.core.trajectory import point_error, segment_waypoints

if TYPE_CHECKING:  # the runner drives this module; imported for the type only
    from selfid_cli.core.loop import Runner


@params
class WaypointParams:
    """The waypoints mode of a trace (stop on a point)."""

    tolerance_mm: float = param(default=0.5, help="a waypoint is settled when the POM stays within this of it, mm (at most 100)", gt=0, le=100)
    hold_steps: int = param(default=3, help="consecutive MPC steps within the tolerance that settle a waypoint (at most 1000)", ge=1, le=1000)
    max_steps: int = param(default=60, help="MPC steps allowed per waypoint; then its final error is recorded as it is (at most 10^5)", ge=1, le=100_000)
    box_mm: tuple[float, float] = param(
        default=(14.4, 12.8), help="width and height of the reachable box centred on the start POM, mm (what `selfid plant "
                                   "check` reports as the largest box around the start; default: the smallest it measured "
                                   "over the five shipped objects, the mustard bottle's); waypoint files outside are refused",
        gt=0)


@dataclasses.dataclass(frozen=True)
class WaypointResult:
    """One waypoint: index i (1-based), target x_i (plane, mm), the final error measured and true
    (mm, at the moment it was recorded), MPC steps spent on it, whether it settled, wall time (s)."""

    index: int
    target: tuple[float, float]
    error: float
    error_true: float | None
    steps: int
    settled: bool
    time_s: float

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def settle_on(runner: Runner, i: int, x_prev: np.ndarray, x_i: np.ndarray) -> WaypointResult:
    """MPC steps towards x_i until it settles or its budget is spent; the result (not yet recorded).

    Raises what the plant raises (GraspLost, PlantFault): the caller ends the trace.
    """
    p = runner.params.waypoints
    W = segment_waypoints(x_prev, x_i, runner.params.loop.waypoint_spacing)
    t0 = time.perf_counter()
    steps = held = 0
    while held < p.hold_steps and steps < p.max_steps:
        runner._mpc_step(i, x_i, W)
        steps += 1
        assert runner.state.z is not None  # observed by the step
        held = held + 1 if point_error(runner.state.z, x_i) <= p.tolerance_mm else 0
    st = runner.state
    assert st.z is not None
    err_true = point_error(st.z_true, x_i) if st.z_true is not None else None
    return WaypointResult(i, (float(x_i[0]), float(x_i[1])), point_error(st.z, x_i), err_true, steps,
                          held >= p.hold_steps, time.perf_counter() - t0)


def trace_waypoints(runner: Runner, X: np.ndarray, z0: np.ndarray) -> None:
    """Settle on each keypoint of X ((T, D) absolute, mm) in turn, starting from z0; each result
    joins ``runner.state.waypoints`` and is reported as a ``waypoint_recorded`` event."""
    st = runner.state
    x_prev = z0[: X.shape[1]]
    for i, x_i in enumerate(X, start=1):
        res = settle_on(runner, i, x_prev, x_i)
        st.waypoints.append(res)
        st.keypoints_reached += int(res.settled)
        word = "settled" if res.settled else f"not settled in {res.steps} steps"
        runner.event(EventKind.WAYPOINT_RECORDED, f"waypoint {i}/{len(X)} {word}: final error {res.error:.3f} mm",
                     **res.to_dict())
        x_prev = x_i


def waypoint_summary(results: list[WaypointResult]) -> dict:
    """The run's waypoint metrics: final errors, how many settled, steps per waypoint."""
    if not results:
        return {"waypoints": None}
    errs = [r.error for r in results]
    trues = [r.error_true for r in results if r.error_true is not None]
    return {"waypoints": [r.to_dict() for r in results],
            "waypoint_error_mean_mm": float(np.mean(errs)), "waypoint_error_max_mm": float(np.max(errs)),
            "waypoint_error_true_mean_mm": float(np.mean(trues)) if trues else None,
            "waypoints_settled": sum(r.settled for r in results),
            "waypoint_steps_mean": float(np.mean([r.steps for r in results]))}
