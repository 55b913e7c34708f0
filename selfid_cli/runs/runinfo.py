"""What a command run was: the typed metadata every run's log (/run) and manifest entry carry.

The report reads runs through this record only (``RunInfo.from_dict``), never through
configuration key paths: if a figure needs a value, it is a field here.
"""

from __future__ import annotations

import dataclasses
import functools
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any


@dataclasses.dataclass(frozen=True)
class RunInfo:
    """One command run.

    initial: exploratory actions made in this run before tracing (0 when it used a model it was
        given); d and a: their split into random and density-chosen (Alg. 2).
    sigma: the MPC optimization scale the run used, action units; alpha, gamma and
        waypoint_spacing: the loop's (Alg. 1), mm (gamma: the error that triggers a model update).
    controller: what chose the controls while tracing (mpc: Alg. 3; broyden, jacobian: baselines).
    condition: the name of the sweep condition the run belongs to ('' outside a sweep's conditions);
        experiment: the name of the sweep (experiment file) the run is a cell of ('' outside one);
        axes: the configuration paths the request (a sweep's cell) set over its configuration,
        path -> value (``{"algorithm.learning.window": 20}``).
    model_points: points in the dataset the run starts with (0: none yet); model_initial: the
        initial exploratory actions behind the model the trace uses -- made in this run, or in
        the session's earlier runs when it traces with the session's model (Fig. 9's level).
    model_sha256, model: the hash of the model file the run starts with and its hyperparameters
        (ManipulationModel.describe); None when it starts without one.
    mode: how the trajectory was traced, 'path' (Alg. 1) or 'waypoints' (stop on each point);
        scale: the factor its keypoints were multiplied by (--scale).
    object_params: the object as the backend knows it (a simulated object's whole file), if any.
    versions: selfid's, Python's and each library's version.
    origin: where the run was made (``origin()``): selfid's git commit (when it runs from a git
        checkout), the command line and the platform.
    For a transfer: the source session, its object, its dataset size and its model's sha256.
    """

    command: str
    variant: str
    seed: int
    backend: str
    object: str
    object_spec: str
    session: str = ""
    run: str = ""
    initial: int = 0
    d: int | None = None
    a: int | None = None
    sigma: float | None = None
    controller: str = "mpc"
    gamma: float | None = None
    trajectory: str | None = None
    trajectory_file: str | None = None
    mode: str = "path"
    scale: float = 1.0
    model_from: str | None = None
    model_points: int = 0
    condition: str = ""
    transferred_from: str | None = None
    source_object: str | None = None
    source_points: int | None = None
    source_model_sha256: str | None = None
    experiment: str = ""
    axes: dict = dataclasses.field(default_factory=dict)
    alpha: float | None = None
    waypoint_spacing: float | None = None
    model_initial: int = 0
    model_sha256: str | None = None
    model: dict | None = None
    object_params: dict | None = None
    versions: dict | None = None
    origin: dict | None = None

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def provenance(self) -> dict:
        """Where a transferred session's model came from, as its manifest records it ({} for a
        session that was explored)."""
        if self.transferred_from is None:
            return {}
        return {"transferred_from": self.transferred_from, "source_object": self.source_object,
                "source_points": self.source_points, "source_model_sha256": self.source_model_sha256}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunInfo:
        """From a log's or manifest's record; unknown keys are ignored, missing ones take their
        defaults (logs written by older versions)."""
        names = {f.name for f in dataclasses.fields(cls)}
        known = {k: v for k, v in data.items() if k in names}
        for k in ("command", "variant", "backend", "object", "object_spec"):
            known.setdefault(k, "?")
        known.setdefault("seed", 0)
        return cls(**known)


@functools.cache
def _git() -> tuple[str | None, bool | None]:
    """The commit of the checkout selfid runs from, and whether its tracked files differ from it;
    (None, None) when selfid is not run from a git checkout of its own (an installed wheel) or
    git is not there."""
    root = Path(__file__).resolve().parents[2]
    if not ((root / ".git").exists() and (root / "pyproject.toml").is_file()):
        return None, None
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
        if head.returncode != 0:
            return None, None
        status = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None, None
    return head.stdout.strip() or None, (bool(status.stdout.strip()) if status.returncode == 0 else None)


def origin() -> dict:
    """git_commit and git_dirty (None outside a git checkout), the process's command line
    (argv), and the platform (platform.platform(), the machine, Python's implementation)."""
    commit, dirty = _git()
    return {"git_commit": commit, "git_dirty": dirty, "argv": list(sys.argv),
            "platform": platform.platform(), "machine": platform.machine(),
            "python": f"{platform.python_implementation()} {platform.python_version()}"}
