"""What a trace did at every step, beside what Eq. 7 averages.

Eq. 7's mean (the paper's metric, logged at each MPC step) leaves out the observations during
adapting actions, and "finished" is judged on the measured POM. From the log alone this module
recomputes, for each action from the trace's first on (MPC and adapting alike), the
manipulation error against the segment of the keypoint being tracked -- the same waypoints
(core.trajectory) the loop used, so at MPC steps it equals the logged error -- measured and
true, and whether the true POM came within alpha of every keypoint.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from selfid_cli.core.records import Phase
from selfid_cli.core.trajectory import manipulation_error, segment_waypoints


@dataclasses.dataclass(frozen=True)
class StepErrors:
    """errors, errors_true: at every action of the trace (MPC and adapting), mm (nan: unknown);
    phases: each one's phase; true_reached: of the keypoints reached (measured POM), those the
    true POM came within alpha of too, of ``total`` (None: no true POM, or alpha not logged)."""

    errors: np.ndarray
    errors_true: np.ndarray
    phases: list[str]
    true_reached: int | None
    total: int


EMPTY = StepErrors(np.zeros(0), np.zeros(0), [], None, 0)


def step_errors(keypoints: np.ndarray | None, start: np.ndarray | None, z: np.ndarray, z_true: np.ndarray | None,
                phases: list[str], step_keypoint: dict[int, int], alpha: float | None,
                spacing: float | None, reached: int) -> StepErrors:
    """keypoints (T, 2) and start (2,), absolute mm; z, z_true (n + 1, 2): the POM after each
    action (row 0: before the first); phases (n,); step_keypoint: the 1-based keypoint each MPC
    action tracked, by action index; reached: keypoints reached by the measured POM. Adapting
    actions track the keypoint of the MPC step that triggered them."""
    if keypoints is None or start is None or spacing is None:
        return EMPTY
    steered = [i for i, p in enumerate(phases) if p in (Phase.MPC, Phase.ADAPT)]
    first_mpc = next((i for i, p in enumerate(phases) if p == Phase.MPC), None)
    if first_mpc is None:
        return dataclasses.replace(EMPTY, total=len(keypoints))
    corners = np.vstack([start[None, :2], keypoints[:, :2]])
    segments = {k: segment_waypoints(corners[k - 1], corners[k], spacing) for k in range(1, len(corners))}
    errs, errs_true, kinds, tracked = [], [], [], []
    current = 1
    for i in (i for i in steered if first_mpc <= i < len(z) - 1):  # actions with their observation
        if phases[i] == Phase.MPC:
            current = step_keypoint.get(i, current)
        W = segments[current]
        errs.append(manipulation_error(z[i + 1], W))
        truth = z_true[i + 1] if z_true is not None else None
        errs_true.append(manipulation_error(truth, W) if truth is not None and np.all(np.isfinite(truth)) else np.nan)
        kinds.append(phases[i])
        tracked.append((i, current))
    return StepErrors(np.array(errs), np.array(errs_true), kinds,
                      _true_reached(keypoints, z_true, tracked, first_mpc, alpha, reached), len(keypoints))


def _true_reached(keypoints: np.ndarray, z_true: np.ndarray | None, tracked: list[tuple[int, int]],
                  first_mpc: int, alpha: float | None, reached: int) -> int | None:
    """Of the ``reached`` keypoints (by the measured POM), how many the true POM came within alpha
    of while they were tracked: from the observation where tracking began (a keypoint reached
    with no step of its own has only that one) through each step that tracked it."""
    if z_true is None or alpha is None or not np.all(np.isfinite(z_true)):
        return None
    begin, count = first_mpc, 0
    for k in range(1, reached + 1):
        steps = [i for i, kk in tracked if kk == k]
        obs = [begin] + [i + 1 for i in steps]
        if steps:
            begin = steps[-1] + 1
        count += bool(np.min(np.linalg.norm(z_true[obs, :2] - keypoints[k - 1, :2], axis=1)) <= alpha)
    return count


def segment_errors(errors: np.ndarray, error_t: np.ndarray, step_keypoint: dict[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 7's errors (as logged, one per MPC step) split by segment: (those of segment 1 -- from
    x_0 to the first keypoint, where a trace anchored at the start before exploration first
    recovers the exploration's drift -- , those of segments 2..T). ``error_t``: the action count
    after each step; ``step_keypoint``: the 1-based keypoint each MPC action tracked."""
    seg = np.array([step_keypoint.get(int(t) - 1, 1) for t in error_t], dtype=int)
    return errors[seg == 1], errors[seg > 1]
