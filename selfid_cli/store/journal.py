"""The session's append-only record of dataset points, written as each action is made.

``dataset.journal`` holds one JSON line per point added to the dataset D (an exploratory or an
adapting action): the run, the control as executed, the observed POM motion, the phase. Each
line goes to the file in one ``write`` on an ``O_APPEND`` descriptor as soon as the point exists,
so a killed process (SIGKILL, a crash) loses no point it made; the file is fsynced when the run
ends. dataset.npz is a snapshot: the manifest records how many journal lines it holds
(``journal_lines``), and a session opened later adds the lines after those -- the points of a run
that never saved -- to the dataset it loads. Floats are written with ``repr``, so a recovered
point equals the one in memory bit for bit.

A last line cut short (power loss mid-write) is ignored on reading and cut off before the next
append, so the file always holds whole lines. Every line is checked before its point joins D: a
run number, ``control_dim`` finite controls, 3 finite motions (mm), a known phase; anything else
names the file and line. A journal is bounded (``MAX_BYTES``, ``MAX_LINE``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path

import numpy as np

from selfid_cli.core.model import Dataset
from selfid_cli.core.records import Phase
from selfid_cli.errors import StorageError, UserError

JOURNAL = "dataset.journal"
MAX_BYTES = 256 << 20  # a point's line is ~120 bytes: 2 million points, 100x a long sweep's session
MAX_LINE = 4096  # bytes; a point of 16 controls is under 1 kB
_PHASES = {Phase.EXPLORE, Phase.ADAPT, Phase.MPC}


@dataclasses.dataclass(frozen=True)
class Point:
    run: int
    u: list[float]
    dz: list[float]
    phase: str


def _point(line: bytes, control_dim: int) -> Point:
    if len(line) > MAX_LINE:
        raise ValueError(f"{len(line)} bytes (a point's line is under {MAX_LINE})")
    d = json.loads(line)
    if not isinstance(d, dict) or set(d) != {"run", "u", "dz", "phase"}:
        raise ValueError("not a journal line")
    run, u, dz, phase = d["run"], d["u"], d["dz"], d["phase"]
    if isinstance(run, bool) or not isinstance(run, int) or run < 1:
        raise ValueError(f"run {run!r} is not a run number")
    for name, v, width in (("u", u, control_dim), ("dz", dz, 3)):
        if not isinstance(v, list) or len(v) != width or \
                not all(not isinstance(x, bool) and isinstance(x, int | float) and math.isfinite(x) for x in v):
            raise ValueError(f"{name} must be {width} finite numbers, got {str(v)[:60]}")
    if phase not in _PHASES:
        raise ValueError(f"unknown phase {str(phase)[:20]!r}")
    return Point(run, [float(x) for x in u], [float(x) for x in dz], phase)


def read_points(path: Path, control_dim: int) -> list[Point]:
    """The whole lines of a journal, in order (a missing file holds none); each checked."""
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_BYTES + 1)
    except FileNotFoundError:
        return []
    except OSError as exc:
        raise UserError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if len(data) > MAX_BYTES:
        raise UserError(f"{path}: larger than {MAX_BYTES >> 20} MB, not a session's journal")
    out = []
    for n, line in enumerate(data.split(b"\n")[:-1], start=1):  # the part after the last newline is torn
        try:
            out.append(_point(line, control_dim))
        except (ValueError, RecursionError) as exc:
            problem = "not a journal line" if isinstance(exc, json.JSONDecodeError | UnicodeDecodeError | RecursionError) \
                else str(exc).splitlines()[0]
            raise UserError(f"{path}:{n}: {problem}; the file is damaged (move it aside to open the session "
                            "without the points it holds)") from None
    return out


def extend(dataset: Dataset | None, points: list[Point], control_dim: int) -> Dataset:
    """``dataset`` (or an empty one) with the journal's ``points`` added."""
    out = dataset.copy() if dataset is not None else Dataset.empty(control_dim)
    for p in points:
        out.add(np.array(p.u), np.array(p.dz), p.phase)
    return out


class JournalWriter:
    """Appends the points one run adds to D (``__call__``, the dataset's listener)."""

    def __init__(self, path: Path, run: int, control_dim: int):
        self.path = Path(path)
        self.run = run
        try:
            self.fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o666)
            self._cut_torn_tail()
        except OSError as exc:
            raise StorageError(f"{self.path}: cannot open for writing: {exc.strerror or exc}") from None
        self.lines = len(read_points(self.path, control_dim))

    def _cut_torn_tail(self) -> None:
        size = os.fstat(self.fd).st_size
        if size == 0:
            return
        with open(self.path, "rb") as f:
            data = f.read()
        keep = data.rfind(b"\n") + 1
        if keep != size:
            os.truncate(self.path, keep)

    def __call__(self, u: np.ndarray, dz: np.ndarray, phase: str) -> None:
        line = json.dumps({"run": self.run, "u": [float(x) for x in np.ravel(u)],
                           "dz": [float(x) for x in np.ravel(dz)], "phase": str(phase)}) + "\n"
        data = line.encode()
        try:
            n = os.write(self.fd, data)
            if n != len(data):  # a short write: the disk filled up mid-line
                raise OSError(28, "short write (no space left on device?)")
        except OSError as exc:
            raise StorageError(f"{self.path}: cannot record a dataset point: {exc.strerror or exc}") from None
        self.lines += 1

    def close(self) -> None:
        if self.fd < 0:
            return
        fd, self.fd = self.fd, -1
        try:
            os.fsync(fd)
        except OSError as exc:
            raise StorageError(f"{self.path}: cannot sync: {exc.strerror or exc}") from None
        finally:
            os.close(fd)
