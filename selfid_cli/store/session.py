"""The session folder: manifest, dataset, models, one MCAP log per command run, run summaries.

Layout::

  SESSION/
    manifest.json     format, created, versions, setup (backend, C, dims, object, variant),
                      the config snapshot, sha256 of each artifact, the runs, provenance
    dataset.journal   every dataset point as it was made, one JSON line each (journal.py)
    dataset.joblib    the dataset D (arrays only), a snapshot of the journal's first lines
    model.joblib      the fitted models Gamma and Gamma^-1
    summary.json      the metrics of every run
    runs/NNN-COMMAND.mcap

Every file is written atomically (storage.py), so a crash leaves either the old or the new
version, never half a file; a failed write is one ``StorageError``. Artifacts are checked
against their recorded hash before they are loaded, and the dataset's points against the
session's setup; a model from another setup is refused. A command reads nothing of a session
before it holds its lock (lifecycle.execute). Refusals are ``UserError`` (one line, exit 2).
"""

from __future__ import annotations

import contextlib
import fcntl
import io
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from selfid_cli.core.model import Dataset, ManipulationModel
from selfid_cli.core.records import Phase, RunStatus
from selfid_cli.errors import StorageError, UserError
from selfid_cli.store import journal
from selfid_cli.store.durable import (
    atomic_write_bytes,
    atomic_write_json,
    joblib_bytes,
    now,
    reason,
    sha256,
    sync_folder,
    versions,
    writing,
)

FORMAT = 1
MANIFEST = "manifest.json"
DATASET = "dataset.joblib"
MODEL = "model.joblib"
SUMMARY = "summary.json"
_SHAPE = {"setup": dict, "runs": list, "artifacts": dict, "config": dict}

__all__ = ["Session", "atomic_write_json"]


def _check_manifest(manifest: Any, mpath: Path) -> dict:
    if not isinstance(manifest, dict):
        raise UserError(f"{mpath}: not a selfid manifest (expected a JSON object)")
    if manifest.get("format") != FORMAT:
        raise UserError(f"{mpath}: unknown session format {manifest.get('format')!r}")
    for key, tp in _SHAPE.items():
        if not isinstance(manifest.get(key), tp):
            raise UserError(f"{mpath}: '{key}' is missing or not a {'mapping' if tp is dict else 'list'}; "
                            "the manifest is damaged")
    for key in ("backend", "control_dim", "pom_dims", "object"):
        if key not in manifest["setup"]:
            raise UserError(f"{mpath}: setup.{key} is missing; the manifest is damaged")
    for i, run in enumerate(manifest["runs"]):
        if not isinstance(run, dict) or not {"id", "name", "status", "log"} <= set(run):
            raise UserError(f"{mpath}: runs[{i}] is not a run entry; the manifest is damaged")
    return manifest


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
        with writing(path, "cannot create the session"):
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
        s = cls(path, cls._read_manifest(path))
        s._mark_stale_runs()
        return s

    @staticmethod
    def _read_manifest(path: Path) -> dict:
        mpath = path / MANIFEST
        try:
            if not path.exists():
                raise UserError(f"{path}: no such session (create one with `selfid explore --session {path}`)")
            if not path.is_dir():
                raise UserError(f"{path}: not a folder, not a session")
            if not mpath.exists():
                raise UserError(f"{path}: not a selfid session (no {MANIFEST})")
            text = mpath.read_text()
        except OSError as exc:
            raise UserError(f"{mpath}: cannot read: {reason(exc)}") from None
        try:
            manifest = json.loads(text)
        except ValueError as exc:
            raise UserError(f"{mpath}: unreadable manifest: {exc}") from None
        manifest = _check_manifest(manifest, mpath)
        if not (path / "runs").is_dir():
            raise UserError(f"{path / 'runs'}: not a folder; the session cannot hold its logs")
        return manifest

    @classmethod
    def exists(cls, path: str | Path) -> bool:
        try:
            return (Path(path) / MANIFEST).exists()
        except OSError:
            return False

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
        if run.get("status") == RunStatus.RUNNING and not pid_alive(run.get("pid")):
            run["status"] = RunStatus.CRASHED
        return run

    def _save_manifest(self) -> None:
        atomic_write_json(self.path / MANIFEST, self.manifest)

    def _mark_stale_runs(self) -> None:
        changed = False
        for run in self.manifest["runs"]:
            if run.get("status") == RunStatus.RUNNING and not pid_alive(run.get("pid")):
                run["status"] = RunStatus.CRASHED
                changed = True
        if changed:
            with contextlib.suppress(StorageError):  # a read-only session still opens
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
    def _read_artifact(self, name: str) -> tuple[Any, dict]:
        """(the loaded object, its manifest entry as it applies to the file found: the recorded
        or the pending version); (None, {}) if there is none."""
        entry = self.manifest["artifacts"].get(name)
        path = self.path / name
        if not isinstance(entry, dict):
            return None, {}
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            raise UserError(f"{path}: missing (the manifest lists it)") from None
        except OSError as exc:
            raise UserError(f"{path}: cannot read: {reason(exc)}") from None
        digest = sha256(data)
        if digest == entry.get("sha256"):
            applies = entry
        elif digest == entry.get("pending"):
            applies = {k[len("pending_"):]: v for k, v in entry.items() if k.startswith("pending_")}
        else:
            raise UserError(f"{path}: contents do not match the hash in {MANIFEST} (modified or corrupt); refusing to load it")
        try:
            import joblib
            return joblib.load(io.BytesIO(data)), {**applies, "sha256": digest}
        except Exception as exc:
            raise UserError(f"{path}: cannot be loaded: {exc}") from None

    def save_model(self, dataset: Dataset, model: ManipulationModel | None, journal_lines: int | None = None) -> None:
        """Save D and the models so that a crash at any point leaves a session that loads.

        The new hashes go into the manifest as 'pending' first, then each file is replaced
        (atomically), then the manifest is committed. A file matching either its recorded or
        its pending hash loads; anything else is refused as modified. A first save needs no
        pending step: a file the manifest does not list is not loaded. Each step is durable
        before the next is made (``sync_folder``); the commit is durable with the next write
        of the folder synced (the run's end). ``journal_lines``: the journal lines D holds
        (None: as many as the journal has).
        """
        lines = len(journal.read_points(self.path / journal.JOURNAL)) if journal_lines is None else journal_lines
        blobs: dict[str, tuple[bytes, dict[str, Any]]] = {
            DATASET: (joblib_bytes(dataset.to_arrays()), {"points": len(dataset), "journal_lines": lines})}
        if model is not None:
            blobs[MODEL] = (joblib_bytes(model), {"points": getattr(model, "n_points_", None)})
        arts = self.manifest["artifacts"]
        if any(name in arts for name in blobs):  # files the manifest lists are replaced: say so first
            for name, (data, extra) in blobs.items():
                entry = arts.setdefault(name, {})
                entry["pending"] = sha256(data)
                entry.update({f"pending_{k}": v for k, v in extra.items()})
            self._save_manifest()
            sync_folder(self.path)
        for name, (data, _) in blobs.items():
            atomic_write_bytes(self.path / name, data)
        sync_folder(self.path)  # the files (and the journal they hold) before the manifest that lists them
        for name, (data, extra) in blobs.items():
            arts[name] = {"sha256": sha256(data), "bytes": len(data), "written": now(), **extra}
        self._save_manifest()

    def _snapshot(self) -> tuple[Dataset | None, int]:
        """The saved dataset (None: none yet) and the number of journal lines it holds."""
        arrays, entry = self._read_artifact(DATASET)
        return (None if arrays is None else self._checked_dataset(arrays)), int(entry.get("journal_lines", 0))

    def unsaved_points(self) -> list[journal.Point]:
        """The journal's points that dataset.joblib does not hold (runs that never saved)."""
        return journal.read_points(self.path / journal.JOURNAL)[self._snapshot()[1]:]

    def load_dataset(self) -> Dataset | None:
        """D: the saved snapshot and every journal point after it (None: no point yet)."""
        saved, folded = self._snapshot()
        tail = journal.read_points(self.path / journal.JOURNAL)[folded:]
        if not tail:
            return saved
        return journal.extend(saved, tail, int(self.setup["control_dim"]))

    def _checked_dataset(self, arrays: Any) -> Dataset:
        where = self.path / DATASET
        if not isinstance(arrays, dict) or not {"U", "dZ", "phase"} <= set(arrays):
            raise UserError(f"{where}: not a selfid dataset")
        try:
            U, dZ = np.asarray(arrays["U"], dtype=float), np.asarray(arrays["dZ"], dtype=float)
            phase = [str(p) for p in np.asarray(arrays["phase"]).ravel()]
        except (TypeError, ValueError) as exc:
            raise UserError(f"{where}: not a selfid dataset: {exc}") from None
        C, dims = self.setup.get("control_dim"), self.setup.get("pom_dims")
        if U.ndim != 2 or U.shape[1] != C or dZ.ndim != 2 or dZ.shape[1] < (dims or 2) or \
                not len(U) == len(dZ) == len(phase):
            raise UserError(f"{where}: arrays of shapes U {U.shape}, dZ {dZ.shape}, phase ({len(phase)},) do not "
                            f"make a dataset of {C} controls and {dims}-D POM motions")
        if not (np.all(np.isfinite(U)) and np.all(np.isfinite(dZ))) or set(phase) - {Phase.EXPLORE, Phase.ADAPT, Phase.MPC}:
            raise UserError(f"{where}: the dataset holds non-finite values or unknown phases")
        return Dataset(U, dZ, phase)

    def load_model(self) -> ManipulationModel | None:
        model, _ = self._read_artifact(MODEL)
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

    def model_sha256(self) -> str | None:
        entry = self.manifest["artifacts"].get(MODEL)
        return entry.get("sha256") if isinstance(entry, dict) else None

    @contextlib.contextmanager
    def lock(self):
        """Hold the session for one command: a second command on it is refused, not interleaved."""
        path = self.path / ".lock"
        try:
            f = open(path, "a+")
        except OSError as exc:
            raise UserError(f"{path}: cannot open the session's lock: {reason(exc)}") from None
        try:
            try:
                fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                f.seek(0)
                holder = f.read().strip() or "another process"
                raise UserError(f"{self.path}: in use by another selfid command (pid {holder}); "
                                "wait for it to finish") from None
            with writing(path):
                f.seek(0)
                f.truncate()
                f.write(str(os.getpid()))
                f.flush()
            # the manifest may have changed while we were not holding the lock
            self.manifest = self._read_manifest(self.path)
            self._mark_stale_runs()
            yield self
        finally:
            try:
                fcntl.flock(f.fileno(), fcntl.LOCK_UN)
            finally:
                f.close()

    # -- runs ---------------------------------------------------------------------------------
    def next_run_id(self) -> int:
        """The id the next ``begin_run`` gives (runs are numbered from 1)."""
        return len(self.manifest["runs"]) + 1

    def begin_run(self, command: str, info: dict) -> dict:
        """Register a run (status 'running') and return its entry, with the log path."""
        n = self.next_run_id()
        name = f"{n:03d}-{command}"
        run = {"id": n, "name": name, "command": command, "started": now(), "finished": None,
               "status": "running", "pid": os.getpid(), "log": f"runs/{name}.mcap", "info": info}
        self.manifest["runs"].append(run)
        self._save_manifest()
        sync_folder(self.path)  # on record before the run does anything: after a power loss it reads 'crashed'
        return run

    def log_path(self, run: dict) -> Path:
        return self.path / run["log"]

    def journal(self, run: dict) -> journal.JournalWriter:
        """The writer of the dataset points ``run`` makes."""
        return journal.JournalWriter(self.path / journal.JOURNAL, int(run["id"]))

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


def pid_alive(pid: Any) -> bool:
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
    try:  # a zombie (exited, not yet reaped: its parent was killed) is not alive
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


_pid_alive = pid_alive  # the older name
