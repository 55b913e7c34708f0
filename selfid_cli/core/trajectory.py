"""Reference trajectories and the geometry of Sec. IV-B: waypoints, nearest waypoint, error.

Positions are in millimetres. A trajectory's keypoints are planar (x, y); the POM is observed in
3-D (x, y, z) but the object moves in a plane and, as in the paper's evaluation (Sec. VI-A), the
error is measured in that plane. ``dims`` below is the number of leading coordinates used.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import numpy as np


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """A named sequence of T keypoints X = {x_1..x_T}, (T, 2) in mm.

    ``relative``: keypoints are offsets from the POM where the trace starts (x_0 = z_0, Alg. 1
    line 2); otherwise they are absolute positions in the camera frame.
    """

    name: str
    keypoints: np.ndarray
    relative: bool = True
    mode: Literal["path", "waypoints"] = "path"  # trace it as a path (Alg. 1) or stop on each point

    def __post_init__(self) -> None:
        kp = np.asarray(self.keypoints, dtype=float)
        if kp.ndim != 2 or kp.shape[1] != 2 or len(kp) < 1:
            raise ValueError(f"keypoints must be a (T, 2) array with T >= 1, got shape {kp.shape}")
        kp.setflags(write=False)
        object.__setattr__(self, "keypoints", kp)
        if self.mode not in ("path", "waypoints"):
            raise ValueError(f"mode must be 'path' or 'waypoints', got {self.mode!r}")

    def scaled(self, factor: float) -> Trajectory:
        """The same trajectory with its keypoints multiplied by ``factor`` (about the start when
        relative, about the camera origin when absolute)."""
        if not (math.isfinite(factor) and factor > 0):
            raise ValueError(f"scale must be a finite number > 0, got {factor}")
        return dataclasses.replace(self, keypoints=self.keypoints * factor)

    def outside_box(self, box: tuple[float, float]) -> int | None:
        """The 0-based index of the first keypoint outside the box (width, height) mm centred on
        the start, or None; only relative keypoints can be checked (None when absolute)."""
        if not self.relative:
            return None
        half = np.asarray(box, dtype=float) / 2
        out = np.nonzero(np.any(np.abs(self.keypoints) > half + 1e-9, axis=1))[0]
        return int(out[0]) if len(out) else None

    def absolute(self, z0: np.ndarray) -> np.ndarray:
        """Keypoints in the camera frame, (T, 2) mm, given the start POM z0 (>= 2 coordinates)."""
        z0 = np.asarray(z0, dtype=float)[:2]
        return self.keypoints + z0 if self.relative else self.keypoints.copy()

    def extent(self, include_start: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box (lo, hi) of the keypoints, relative to the start when ``relative``."""
        pts = self.keypoints
        if include_start and self.relative:
            pts = np.vstack([np.zeros((1, 2)), pts])
        return pts.min(axis=0), pts.max(axis=0)

    def max_segment(self) -> float:
        """Longest distance between consecutive keypoints (start included when relative), mm."""
        pts = np.vstack([np.zeros((1, 2)), self.keypoints]) if self.relative else self.keypoints
        if len(pts) < 2:
            return 0.0
        return float(np.max(np.linalg.norm(np.diff(pts, axis=0), axis=1)))

    def length(self) -> float:
        """Length of the path through the keypoints (from the start when relative), mm."""
        pts = np.vstack([np.zeros((1, 2)), self.keypoints]) if self.relative else self.keypoints
        return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


def segment_waypoints(x_prev: np.ndarray, x_next: np.ndarray, spacing: float) -> np.ndarray:
    """W_i: M waypoints linearly interpolated from x_{i-1} to x_i (Sec. IV-B), (M, D) in mm.

    w^1 = x_{i-1} and w^M = x_i; M = ceil(|x_i - x_{i-1}| / spacing) + 1, at least 2, so
    consecutive waypoints are at most ``spacing`` apart and evenly spaced.
    """
    x_prev = np.asarray(x_prev, dtype=float)
    x_next = np.asarray(x_next, dtype=float)
    if spacing <= 0:
        raise ValueError("spacing must be > 0")
    length = float(np.linalg.norm(x_next - x_prev))
    m = max(2, int(math.ceil(length / spacing - 1e-9)) + 1)
    s = np.linspace(0.0, 1.0, m)[:, None]
    return x_prev + s * (x_next - x_prev)


def nearest_waypoint(z: np.ndarray, waypoints: np.ndarray) -> int:
    """j* of Eq. 6, 0-based: the index of the waypoint nearest to z (ties: the first).

    Only the first ``waypoints.shape[1]`` coordinates of z are used.
    """
    d = waypoints.shape[1]
    diff = waypoints - np.asarray(z, dtype=float)[:d]
    diff *= diff  # np.linalg.norm(axis=1) of real values, without its Python layer: the same numbers
    return int(np.argmin(np.sqrt(np.add.reduce(diff, axis=1))))


def point_error(z: np.ndarray, x: np.ndarray) -> float:
    """Distance in the plane from the POM z to the point x, mm (the waypoints mode's error)."""
    return float(np.linalg.norm(np.asarray(z, dtype=float)[:2] - np.asarray(x, dtype=float)[:2]))


def manipulation_error(z: np.ndarray, waypoints: np.ndarray) -> float:
    """eps_t of Eq. 7: distance from z to its nearest waypoint, mm (same coordinates as W)."""
    d = waypoints.shape[1]
    return float(np.min(np.linalg.norm(waypoints - np.asarray(z, dtype=float)[:d], axis=1)))


def inside_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Which of ``points`` (m, 2) lie inside the closed ``polygon`` (k, 2) (even-odd rule), (m,) bool."""
    P = np.asarray(points, dtype=float).reshape(-1, 2)
    V = np.asarray(polygon, dtype=float)
    x, y = P[:, 0:1], P[:, 1:2]
    x1, y1 = V[:, 0][None, :], V[:, 1][None, :]
    x2, y2 = np.roll(V[:, 0], -1)[None, :], np.roll(V[:, 1], -1)[None, :]
    crosses = (y1 > y) != (y2 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
    return np.sum(crosses & (x < xint), axis=1) % 2 == 1


def first_outside(trajectory: Trajectory, region: np.ndarray, spacing: float = 0.25) -> tuple[int, np.ndarray] | None:
    """The first place a relative trajectory leaves ``region`` (a polygon around its start, mm):
    (1-based keypoint index of the segment it happens on, the point, mm from the start); None if
    the whole path -- start, keypoints and the segments between them, every ``spacing`` mm --
    stays inside. Absolute trajectories cannot be checked before the start is known: None."""
    if not trajectory.relative:
        return None
    corners = np.vstack([np.zeros((1, 2)), trajectory.keypoints])
    for i in range(1, len(corners)):
        pts = segment_waypoints(corners[i - 1], corners[i], spacing)
        ok = inside_polygon(pts, region)
        if not ok.all():
            return i, pts[int(np.argmin(ok))]
    return None
