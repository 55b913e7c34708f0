"""The session folder: manifest, dataset, models, one MCAP log per command run, run summaries.

Layout::

  SESSION/
    manifest.json     format, created, versions, setup (backend, C, dims, object, variant),
                      the config snapshot, sha256 of each artifact, the runs, provenance
    dataset.joblib    the dataset D (arrays only)
    model.joblib      the fitted models Gamma and Gamma^-1
    summary.json      the metrics of every run
    runs/NNN-COMMAND.mcap

Every file is written atomically (a temporary file in the same folder, fsync, rename), so a
crash leaves either the old or the new version, never half a file. Artifacts are checked
against their recorded hash before they are loaded; a model from an incompatible setup is
refused. Both refusals are ``UserError`` (one line, exit 2).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import fcntl
import hashlib
import io
import json
import os
import platform
import tempfile
from importlib import metadata
from pathlib import Path
from typing import Any

import joblib

from selfid_cli import __version__
from selfid_cli.core.model import Dataset, ManipulationModel
from selfid_cli.errors import UserError

FORMAT = 1
MANIFEST = "manifest.json"
DATASET = "dataset.joblib"
MODEL = "model.joblib"
SUMMARY = "summary.json"
LIBRARIES = ("numpy", "scikit-learn", "scipy", "joblib", "mujoco", "mcap", "typer", "pyyaml",
             "opencv-python-headless", "pupil-apriltags", "dynamixel-sdk", "matplotlib")


def now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def versions() -> dict:
    out: dict[str, str | None] = {"selfid": __version__, "python": platform.python_version()}
    for lib in LIBRARIES:
        try:
            out[lib] = metadata.version(lib)
        except metadata.PackageNotFoundError:
            out[lib] = None
    return out


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that a crash leaves the old file or the new one."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    try:  # make the rename durable too
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass


def atomic_write_json(path: Path, obj: Any) -> None:
    atomic_write_bytes(path, (json.dumps(obj, indent=2, sort_keys=False) + "\n").encode())


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _joblib_bytes(obj: Any) -> bytes:
    buf = io.BytesIO()
    joblib.dump(obj, buf, compress=3)
    return buf.getvalue()


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


class Session:
    """An open session folder. Create with ``Session.create`` or open with ``Session.open``."""

    def __init__(self, path: Path, manifest: dict):
        self.path = Path(path)
        self.manifest = manifest

    # -- creating and opening -------------------------------------------------------------
    @classmethod
    def create(cls, path: str | Path, setup: dict, config: dict, provenance: dict | None = None) -> Session:
        """A new session at ``path``; refuses a folder that already holds files."""
        path = Path(path)
        if path.exists() and not path.is_dir():
            raise UserError(f"{path}: exists and is not a folder")
        if path.is_dir() and any(path.iterdir()):
            if (path / MANIFEST).exists():
                raise UserError(f"{path}: a session already exists there")
            raise UserError(f"{path}: folder is not empty and not a session; choose a new folder")
        path.mkdir(parents=True, exist_ok=True)
        (path / "runs").mkdir(exist_ok=True)
        manifest = {"format": FORMAT, "created": now(), "versions": versions(), "setup": setup,
                    "config": config, "artifacts": {}, "runs": [], "provenance": provenance or {}}
        s = cls(path, manifest)
        s._save_manifest()
        atomic_write_json(path / SUMMARY, {"runs": []})
        return s

    @classmethod
    def open(cls, path: str | Path) -> Session:
        path = Path(path)
        mpath = path / MANIFEST
        if not path.exists():
            raise UserError(f"{path}: no such session (create one with `selfid explore --session {path}`)")
        if not mpath.exists():
            raise UserError(f"{path}: not a selfid session (no {MANIFEST})")
        try:
            manifest = json.loads(mpath.read_text())
        except (OSError, ValueError) as exc:
            raise UserError(f"{mpath}: unreadable manifest: {exc}") from None
        if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
            raise UserError(f"{mpath}: unknown session format {manifest.get('format') if isinstance(manifest, dict) else None!r}")
        s = cls(path, manifest)
        s._mark_stale_runs()
        return s

    @classmethod
    def exists(cls, path: str | Path) -> bool:
        return (Path(path) / MANIFEST).exists()

    @staticmethod
    def last_run(path: str | Path) -> dict | None:
        """The last run entry of the session at ``path`` without opening it (no lock, no
        repair): None if there is no readable session or no run. A run whose process is gone
        reads as 'crashed'."""
        try:
            runs = json.loads((Path(path) / MANIFEST).read_text()).get("runs", [])
        except (OSError, ValueError, AttributeError):
            return None
        if not runs or not isinstance(runs[-1], dict):
            return None
        run = dict(runs[-1])
        if run.get("status") == "running" and not _pid_alive(run.get("pid")):
            run["status"] = "crashed"
        return run

    def _save_manifest(self) -> None:
        atomic_write_json(self.path / MANIFEST, self.manifest)

    def _mark_stale_runs(self) -> None:
        changed = False
        for run in self.manifest["runs"]:
            if run.get("status") == "running" and not _pid_alive(run.get("pid")):
                run["status"] = "crashed"
                changed = True
        if changed:
            self._save_manifest()

    # -- setup compatibility ----------------------------------------------------------------
    @property
    def setup(self) -> dict:
        return self.manifest["setup"]

    def check_compatible(self, backend: str, control_dim: int, pom_dims: int, allow_other_backend: bool = False) -> None:
        """Refuse to use this session's model on an incompatible setup."""
        s = self.setup
        if s.get("control_dim") != control_dim:
            raise UserError(f"{self.path}: the model has control dimension {s.get('control_dim')}, "
                            f"this plant has {control_dim}")
        if s.get("pom_dims") != pom_dims:
            raise UserError(f"{self.path}: the model maps {s.get('pom_dims')}-D POM motions, this configuration "
                            f"uses {pom_dims}-D (model.pom_dims)")
        if s.get("backend") != backend and not allow_other_backend:
            raise UserError(f"{self.path}: the model was learned on the {s.get('backend')} backend, not {backend} "
                            "(pass --any-backend to use it anyway)")

    # -- artifacts ----------------------------------------------------------------------------
    def _read_artifact(self, name: str) -> Any:
        entry = self.manifest["artifacts"].get(name)
        path = self.path / name
        if entry is None or "sha256" not in entry and not path.exists():
            return None
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            raise UserError(f"{path}: missing (the manifest lists it)") from None
        if sha256(data) not in (entry.get("sha256"), entry.get("pending")):
            raise UserError(f"{path}: contents do not match the hash in {MANIFEST} (modified or corrupt); refusing to load it")
        try:
            return joblib.load(io.BytesIO(data))
        except Exception as exc:
            raise UserError(f"{path}: cannot be loaded: {exc}") from None

    def save_model(self, dataset: Dataset, model: ManipulationModel | None) -> None:
        """Save D and the models so that a crash at any point leaves a session that loads.

        The new hashes go into the manifest as 'pending' first, then each file is replaced
        (atomically), then the manifest is committed. A file matching either its recorded or
        its pending hash loads; anything else is refused as modified.
        """
        blobs = {DATASET: _joblib_bytes(dataset.to_arrays())}
        if model is not None:
            blobs[MODEL] = _joblib_bytes(model)
        arts = self.manifest["artifacts"]
        for name, data in blobs.items():
            arts.setdefault(name, {})["pending"] = sha256(data)
        self._save_manifest()
        for name, data in blobs.items():
            atomic_write_bytes(self.path / name, data)
        for name, data in blobs.items():
            arts[name] = {"sha256": sha256(data), "bytes": len(data), "written": now()}
        self._save_manifest()

    def load_dataset(self) -> Dataset | None:
        arrays = self._read_artifact(DATASET)
        if arrays is None:
            return None
        if not isinstance(arrays, dict) or not {"U", "dZ", "phase"} <= set(arrays):
            raise UserError(f"{self.path / DATASET}: not a selfid dataset")
        return Dataset.from_arrays(arrays)

    def load_model(self) -> ManipulationModel | None:
        model = self._read_artifact(MODEL)
        if model is None:
            return None
        if not isinstance(model, ManipulationModel):
            raise UserError(f"{self.path / MODEL}: not a selfid model")
        s = self.setup
        # the hash says the file is the one saved; this says it fits the session it is in
        if getattr(model, "control_dim_", None) != s.get("control_dim") or model.dims != s.get("pom_dims"):
            raise UserError(f"{self.path / MODEL}: a model of {getattr(model, 'control_dim_', '?')} controls and "
                            f"{model.dims}-D POM motions, but the session is {s.get('control_dim')} controls and "
                            f"{s.get('pom_dims')}-D; refusing to load it")
        return model

    @contextlib.contextmanager
    def lock(self):
        """Hold the session for one command: a second command on it is refused, not interleaved."""
        path = self.path / ".lock"
        f = open(path, "a+")
        try:
            try:
                fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                f.seek(0)
                holder = f.read().strip() or "another process"
                raise UserError(f"{self.path}: in use by another selfid command (pid {holder}); "
                                "wait for it to finish") from None
            f.seek(0)
            f.truncate()
            f.write(str(os.getpid()))
            f.flush()
            # the manifest may have changed while we were not holding the lock
            fresh = json.loads((self.path / MANIFEST).read_text())
            self.manifest = fresh
            yield self
        finally:
            try:
                fcntl.flock(f.fileno(), fcntl.LOCK_UN)
            finally:
                f.close()

    # -- runs ---------------------------------------------------------------------------------
    def begin_run(self, command: str, info: dict) -> dict:
        """Register a run (status 'running') and return its entry, with the log path."""
        n = len(self.manifest["runs"]) + 1
        name = f"{n:03d}-{command}"
        run = {"id": n, "name": name, "command": command, "started": now(), "finished": None,
               "status": "running", "pid": os.getpid(), "log": f"runs/{name}.mcap", "info": info}
        self.manifest["runs"].append(run)
        self._save_manifest()
        return run

    def log_path(self, run: dict) -> Path:
        return self.path / run["log"]

    def end_run(self, run: dict, status: str, metrics: dict) -> None:
        run["status"] = status
        run["finished"] = now()
        run["metrics"] = metrics
        self._save_manifest()
        summary_path = self.path / SUMMARY
        try:
            summary = json.loads(summary_path.read_text())
        except (OSError, ValueError):
            summary = {"runs": []}
        summary["runs"] = [r for r in summary.get("runs", []) if r.get("id") != run["id"]]
        summary["runs"].append({"id": run["id"], "name": run["name"], "command": run["command"],
                                "status": status, "started": run["started"], "finished": run["finished"],
                                "info": run["info"], "metrics": metrics})
        atomic_write_json(summary_path, summary)



def _pid_alive(pid: Any) -> bool:
    if not isinstance(pid, int) or pid <= 0:
        return False
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
