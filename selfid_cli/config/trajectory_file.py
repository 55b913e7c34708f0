"""Trajectory files (YAML) into ``core.trajectory.Trajectory``.

This project's format::

    name: square            # optional, defaults to the file name
    units: mm               # only mm
    frame: relative         # relative (to the start POM, the default) or absolute (camera frame)
    mode: path              # path (Alg. 1, the default) or waypoints (stop on each point)
    keypoints:              # at least one [x, y] pair, in mm (|x|, |y| <= 1000), each differing
      - [0.0, -3.0]         # from the one before it (the first, in a relative file, from the start)
      - [3.0, -3.0]

The competition's task files (the in-hand manipulation track of the Robotic Grasping and
Manipulation Competition) are read too: a ``waypoints:`` list of [x, y, z] in metres relative to
the start position (optionally a name and a description); they are traced in waypoints mode.
The hand moves the object in the camera's x-y plane, so z must be 0.

``scale`` multiplies every keypoint (a task file scaled into the hand's reach). In waypoints
mode and for task files the keypoints, once scaled, must lie inside the reachable box around the
start (``algorithm.waypoints.box_mm``, what ``selfid plant check`` measures). A bad file raises
``ConfigError`` naming the file, line and field.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Literal

import numpy as np

from selfid_cli.config.resources import resolve
from selfid_cli.config.typedyaml import YamlDoc, load_yaml
from selfid_cli.core.generated import GeneratedNameError, generated_trajectory, is_generated
from selfid_cli.core.trajectory import Trajectory
from selfid_cli.errors import UserError

_KEYS = ("name", "units", "frame", "mode", "keypoints", "description")
_TASK_KEYS = ("name", "description", "waypoints")
MODES = ("path", "waypoints")
MAX_MM = 1000.0  # keypoints are offsets of an object in a hand: a metre is already absurd
MIN_SEGMENT_MM = 0.05  # a scaled path whose every segment is shorter is below the POM's noise (0.1 mm std)
MAX_KEYPOINTS = 10_000  # each is up to max_steps_per_keypoint MPC steps (60): 600,000 steps is days on a hand


def _number(v) -> bool:
    # an int beyond 1e300 would overflow float(); any beyond MAX_MM is refused by the caller
    return not isinstance(v, bool) and (isinstance(v, float) and math.isfinite(v) or
                                        isinstance(v, int) and abs(v) < 10 ** 300)


def _name(doc: YamlDoc, data: dict, default_name: str) -> str:
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise doc.error(("name",), f"expected a non-empty string, got {name!r}")
    return name


def _parse_keypoints(doc: YamlDoc, data: dict, default_name: str) -> tuple[Trajectory, str]:
    for key in data:
        if key not in _KEYS:
            raise doc.error((key,), f"unknown field (known: {', '.join(_KEYS)}; or a task file's {', '.join(_TASK_KEYS)})")
    name = _name(doc, data, default_name)
    units = data.get("units", "mm")
    if units != "mm":
        raise doc.error(("units",), f"only 'mm' is supported, got {units!r}")
    frame = data.get("frame", "relative")
    if frame not in ("relative", "absolute"):
        raise doc.error(("frame",), f"expected 'relative' or 'absolute', got {frame!r}")
    mode = data.get("mode", "path")
    if mode not in MODES:
        raise doc.error(("mode",), f"expected 'path' or 'waypoints', got {mode!r}")
    if "keypoints" not in data:
        raise doc.error((), "missing required field 'keypoints' (or a task file's 'waypoints')")
    kps = data["keypoints"]
    if not isinstance(kps, list) or not kps:
        raise doc.error(("keypoints",), "expected a non-empty list of [x, y] pairs in mm")
    if len(kps) > MAX_KEYPOINTS:
        raise doc.error(("keypoints",), f"{len(kps)} keypoints (at most {MAX_KEYPOINTS})")
    rows = []
    relative = frame == "relative"
    prev = [0.0, 0.0] if relative else None
    for i, kp in enumerate(kps):
        path = ("keypoints", i)
        if not isinstance(kp, list) or len(kp) != 2:
            raise doc.error(path, f"expected a pair [x, y] in mm, got {kp!r}")
        if not all(_number(v) for v in kp):
            raise doc.error(path, f"expected finite numbers, got {kp!r}")
        for v in kp:
            if abs(v) > MAX_MM:
                raise doc.error(path, f"{v:g} mm is beyond any in-hand motion (at most {MAX_MM:g} mm)")
        row = [float(kp[0]), float(kp[1])]
        if row == prev:
            what = "the start (a relative trajectory begins there)" if i == 0 else f"keypoints[{i - 1}]"
            raise doc.error(path, f"{kp!r} repeats {what}: a keypoint must differ from the one before it")
        rows.append(row)
        prev = row
    return Trajectory(name=name, keypoints=np.array(rows), relative=relative, mode=mode), "keypoints"


def _parse_task(doc: YamlDoc, data: dict, default_name: str) -> tuple[Trajectory, str]:
    """A competition task file: waypoints [x, y, z] in metres, relative to the start."""
    for key in data:
        if key not in _TASK_KEYS:
            raise doc.error((key,), f"unknown field in a task file (known: {', '.join(_TASK_KEYS)})")
    name = _name(doc, data, default_name)
    wps = data["waypoints"]
    if not isinstance(wps, list) or not wps:
        raise doc.error(("waypoints",), "expected a non-empty list of [x, y, z] in metres")
    if len(wps) > MAX_KEYPOINTS:
        raise doc.error(("waypoints",), f"{len(wps)} waypoints (at most {MAX_KEYPOINTS})")
    rows = []
    for i, wp in enumerate(wps):
        path = ("waypoints", i)
        if not isinstance(wp, list) or len(wp) != 3 or not all(_number(v) for v in wp):
            raise doc.error(path, f"expected [x, y, z] in metres (finite numbers), got {wp!r}")
        if any(abs(v) > MAX_MM / 1000.0 for v in wp[:2]):
            raise doc.error(path, f"{wp!r} m is beyond any in-hand motion (at most {MAX_MM / 1000.0:g} m)")
        if abs(wp[2]) > 1e-9:
            raise doc.error(path, f"z = {wp[2]} m: the hand moves the object in the camera's x-y plane only, "
                                  "so z must be 0")
        rows.append([1000.0 * wp[0], 1000.0 * wp[1]])
    return Trajectory(name=name, keypoints=np.array(rows), relative=True, mode="waypoints"), "waypoints"


def parse_trajectory(doc: YamlDoc, default_name: str, scale: float = 1.0, mode: str | None = None,
                     box: tuple[float, float] | None = None) -> Trajectory:
    """The trajectory of a parsed file; ``mode`` overrides the file's; ``box`` (width, height mm)
    is checked in waypoints mode and for task files."""
    data = doc.data
    if not isinstance(data, dict):
        raise doc.error((), "expected a mapping with 'keypoints' (and optionally name, units, frame, mode), "
                            "or a task file's 'waypoints'")
    task = "waypoints" in data
    traj, field = _parse_task(doc, data, default_name) if task else _parse_keypoints(doc, data, default_name)
    return _finish(traj, scale, mode, box, task, lambda where, problem: doc.error((field, *where), problem))


def _finish(traj: Trajectory, scale: float, mode: str | None, box: tuple[float, float] | None, task: bool,
            error: Callable[[tuple, str], Exception]) -> Trajectory:
    """What follows the parse, one path for files and generated trajectories: ``mode``, ``scale``
    and the checks after it (MAX_MM, MIN_SEGMENT_MM), the box in waypoints mode and for task files.
    ``error(where, problem)`` is the error naming the keypoint (``where``: its index, or nothing)."""
    if mode is not None:
        traj = Trajectory(traj.name, traj.keypoints, traj.relative, mode=_mode(mode))
    if scale != 1.0:
        traj = traj.scaled(scale)
        far = int(np.argmax(np.abs(traj.keypoints).max(axis=1)))
        if np.abs(traj.keypoints[far]).max() > MAX_MM:
            raise error((far,), f"{np.abs(traj.keypoints[far]).max():.4g} mm after --scale {scale:g} is beyond "
                                f"any in-hand motion (at most {MAX_MM:g} mm)")
        if traj.relative and traj.max_segment() < MIN_SEGMENT_MM:
            raise error((), f"after --scale {scale:g} no segment is longer than {traj.max_segment():.3g} mm: "
                            f"below the camera's resolution ({MIN_SEGMENT_MM:g} mm), nothing to trace")
    if box is not None and (task or traj.mode == "waypoints"):
        i = traj.outside_box(box)
        if i is not None:
            x, y = traj.keypoints[i]
            after = f" after --scale {scale:g}" if scale != 1.0 else ""
            raise error((i,), f"({x:.2f}, {y:.2f}) mm from the start{after} is outside the reachable box "
                              f"{box[0]:g} x {box[1]:g} mm around it (algorithm.waypoints.box_mm, "
                              "measured by `selfid plant check`); scale the file down with --scale")
    return traj


def _mode(mode: str) -> Literal["path", "waypoints"]:
    if mode not in MODES:
        raise UserError(f"--mode must be 'path' or 'waypoints', got {mode!r}")
    return "path" if mode == "path" else "waypoints"


def check_scale(scale: float) -> float:
    if not (math.isfinite(scale) and scale > 0):
        raise UserError(f"--scale must be a finite number > 0, got {scale}")
    return float(scale)


def load_trajectory(name_or_path: str | Path, scale: float = 1.0, mode: str | None = None,
                    box: tuple[float, float] | None = None) -> Trajectory:
    """Load a shipped trajectory by name ('square'), a generated one ('gen:polygon:17',
    core/generated.py) or a user's file by path."""
    if is_generated(str(name_or_path)):
        try:
            traj = generated_trajectory(str(name_or_path))
        except GeneratedNameError as exc:
            raise UserError(str(exc)) from None
        return _finish(traj, check_scale(scale), mode, box, False,
                       lambda where, problem: UserError(f"{traj.name}: keypoints{''.join(f'[{i}]' for i in where)}: "
                                                        f"{problem}"))
    path = resolve("trajectories", str(name_or_path))
    return parse_trajectory(load_yaml(path), default_name=Path(path).stem, scale=check_scale(scale),
                            mode=None if mode is None else _mode(mode), box=box)
