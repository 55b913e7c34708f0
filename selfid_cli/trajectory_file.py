"""Trajectory files (YAML) into ``core.trajectory.Trajectory``.

Format::

    name: square            # optional, defaults to the file name
    units: mm               # only mm
    frame: relative         # relative (to the start POM, the default) or absolute (camera frame)
    keypoints:              # at least one [x, y] pair, in mm (|x|, |y| <= 1000), each differing
      - [0.0, -3.0]         # from the one before it (the first, in a relative file, from the start)
      - [3.0, -3.0]

A bad file raises ``ConfigError`` naming the file, line and field.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from selfid_cli.core.trajectory import Trajectory
from selfid_cli.resources import resolve
from selfid_cli.typedyaml import YamlDoc, load_yaml

_KEYS = ("name", "units", "frame", "keypoints", "description")
MAX_MM = 1000.0  # keypoints are offsets of an object in a hand: a metre is already absurd


def parse_trajectory(doc: YamlDoc, default_name: str) -> Trajectory:
    data = doc.data
    if not isinstance(data, dict):
        raise doc.error((), "expected a mapping with 'keypoints' (and optionally name, units, frame)")
    for key in data:
        if key not in _KEYS:
            raise doc.error((key,), f"unknown field (known: {', '.join(_KEYS)})")
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise doc.error(("name",), f"expected a non-empty string, got {name!r}")
    units = data.get("units", "mm")
    if units != "mm":
        raise doc.error(("units",), f"only 'mm' is supported, got {units!r}")
    frame = data.get("frame", "relative")
    if frame not in ("relative", "absolute"):
        raise doc.error(("frame",), f"expected 'relative' or 'absolute', got {frame!r}")
    if "keypoints" not in data:
        raise doc.error((), "missing required field 'keypoints'")
    kps = data["keypoints"]
    if not isinstance(kps, list) or not kps:
        raise doc.error(("keypoints",), "expected a non-empty list of [x, y] pairs in mm")
    rows = []
    relative = frame == "relative"
    prev = [0.0, 0.0] if relative else None
    for i, kp in enumerate(kps):
        path = ("keypoints", i)
        if not isinstance(kp, list) or len(kp) != 2:
            raise doc.error(path, f"expected a pair [x, y] in mm, got {kp!r}")
        for v in kp:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise doc.error(path, f"expected finite numbers, got {kp!r}")
            if abs(v) > MAX_MM:
                raise doc.error(path, f"{v:g} mm is beyond any in-hand motion (at most {MAX_MM:g} mm)")
        row = [float(kp[0]), float(kp[1])]
        if row == prev:
            what = "the start (a relative trajectory begins there)" if i == 0 else f"keypoints[{i - 1}]"
            raise doc.error(path, f"{kp!r} repeats {what}: a keypoint must differ from the one before it")
        rows.append(row)
        prev = row
    return Trajectory(name=name, keypoints=np.array(rows), relative=relative)


def load_trajectory(name_or_path: str | Path) -> Trajectory:
    """Load a shipped trajectory by name ('square') or a user's file by path."""
    path = resolve("trajectories", str(name_or_path))
    return parse_trajectory(load_yaml(path), default_name=Path(path).stem)
