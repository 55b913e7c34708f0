"""The session's append-only record of dataset points, written as each action is made.

``dataset.journal`` holds one JSON line per point added to the dataset D (an exploratory or an
adapting action): the run, the control as executed, the observed POM motion, the phase. Each
line goes to the file in one ``write`` on an ``O_APPEND`` descriptor as soon as the point exists,
so a killed process (SIGKILL, a crash) loses no point it made; the file is fsynced when the run
ends. dataset.joblib is a snapshot: the manifest records how many journal lines it holds
(``journal_lines``), and a session opened later adds the lines after those -- the points of a run
that never saved -- to the dataset it loads. Floats are written with ``repr``, so a recovered
point equals the one in memory bit for bit.

A last line cut short (power loss mid-write) is ignored on reading and cut off before the next
append, so the file always holds whole lines.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import numpy as np

from selfid_cli.core.model import Dataset
from selfid_cli.errors import StorageError

JOURNAL = "dataset.journal"


@dataclasses.dataclass(frozen=True)
class Point:
    run: int
    u: list[float]
    dz: list[float]
    phase: str


def read_points(path: Path) -> list[Point]:
    """The whole lines of a journal, in order (a missing file holds none)."""
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        return []
    except OSError as exc:
        raise StorageError(f"{path}: cannot read: {exc.strerror or exc}") from None
    out = []
    for n, line in enumerate(data.split(b"\n")[:-1], start=1):  # the part after the last newline is torn
        try:
            d = json.loads(line)
            out.append(Point(int(d["run"]), [float(x) for x in d["u"]], [float(x) for x in d["dz"]], str(d["phase"])))
        except (ValueError, KeyError, TypeError):
            raise StorageError(f"{path}:{n}: not a journal line; the file is damaged (move it aside to open the "
                               "session without the points it holds)") from None
    return out


def extend(dataset: Dataset | None, points: list[Point], control_dim: int) -> Dataset:
    """``dataset`` (or an empty one) with the journal's ``points`` added."""
    out = dataset.copy() if dataset is not None else Dataset.empty(control_dim)
    for p in points:
        out.add(np.array(p.u), np.array(p.dz), p.phase)
    return out


class JournalWriter:
    """Appends the points one run adds to D (``__call__``, the dataset's listener)."""

    def __init__(self, path: Path, run: int):
        self.path = Path(path)
        self.run = run
        try:
            self.fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o666)
            self._cut_torn_tail()
        except OSError as exc:
            raise StorageError(f"{self.path}: cannot open for writing: {exc.strerror or exc}") from None
        self.lines = len(read_points(self.path))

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
