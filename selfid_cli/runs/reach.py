"""The reach guard: a trajectory that leaves the object's known reachable region is refused."""

from __future__ import annotations

import numpy as np

from selfid_cli.core.trajectory import Trajectory, first_outside
from selfid_cli.errors import UserError
from selfid_cli.plants import registry


def guard_reach(traj: Trajectory, ref: registry.ObjectRef, force: bool, start: np.ndarray | None = None) -> None:
    """The path stays in the object's known reachable region, unless ``force``; an absolute
    trajectory is checked relative to ``start`` (the POM the trace starts from; None: not yet known)."""
    if ref.reach is None or force:
        return
    if not traj.relative:
        if start is None:
            return
        traj = Trajectory(traj.name, traj.keypoints - np.asarray(start, dtype=float)[:2], relative=True, mode=traj.mode)
    out = first_outside(traj, np.asarray(ref.reach))
    if out is not None:
        i, p = out
        raise UserError(f"trajectory {traj.name!r} leaves the reachable region of {ref.name!r} on its way to keypoint "
                        f"{i}, at [{p[0]:.1f}, {p[1]:.1f}] mm from the start ({ref.reach_source}); the grasp would "
                        "likely be lost there. Pass --force to trace it anyway (the run then stops, holding the "
                        "object, if the grasp weakens)")
