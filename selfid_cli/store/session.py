"""The session folder: manifest, dataset, models, one MCAP log per command run, run summaries.

Layout::

  SESSION/
    manifest.json     format, created, versions, setup (backend, C, dims, object, variant),
                      the config snapshot, sha256 of each artifact, the runs, provenance
    dataset.journal   every dataset point as it was made, one JSON line each (journal.py)
    dataset.npz       the dataset D, a snapshot of the journal's first lines
    model.npz         the fitted models Gamma and Gamma^-1 (their arrays and hyperparameters)
    summary.json      the metrics of every run
    runs/NNN-COMMAND.mcap

Every file is written atomically (storage.py), so a crash leaves either the old or the new
version, never half a file; a failed write is one ``StorageError``. Artifacts are checked
against their recorded hash before they are loaded, and the dataset's points against the
session's setup; a model from another setup is refused. dataset.npz and model.npz hold plain
arrays and JSON only (store/arrayfile.py, modelfile.py): loading a session never runs code from
it. Sessions of the older format (format 1: joblib pickles) are refused, naming ``selfid session
migrate`` (store/migrate.py), never unpickled by a command. The setup is bound by its hash
(``setup_sha256``): an edited setup is refused. A command reads nothing of a session before it
holds its lock (lifecycle.execute). Refusals are ``UserError`` (one line, exit 2).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
from pathlib import Path
from typing import Any

from selfid_cli.core.model import Dataset, ManipulationModel
from selfid_cli.core.records import RunStatus
from selfid_cli.errors import StorageError, UserError
from selfid_cli.store import journal, modelfile
from selfid_cli.store.durable import (
    atomic_write_bytes,
    atomic_write_json,
    now,
    reason,
    release,
    reserve,
    sha256,
    sync_folder,
    versions,
    writing,
)
from selfid_cli.store.manifest import FORMAT, MANIFEST, MAX_MANIFEST, check_manifest, pid_alive, setup_sha256

DATASET = "dataset.npz"
MODEL = "model.npz"
SUMMARY = "summary.json"
RESERVE = ".reserve"

__all__ = ["Session", "atomic_write_json", "pid_alive"]


class Session:
    """An open session folder. Create with ``Session.create`` or open with ``Session.open``."""

    formats: tuple[int, ...] = (FORMAT,)  # the manifest formats it opens (store/migrate.py: the old one too)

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
            made = not path.exists()
            path.mkdir(parents=True, exist_ok=True)
        manifest = {"format": FORMAT, "created": now(), "versions": versions(), "setup": setup,
                    "setup_sha256": setup_sha256(setup), "config": config, "artifacts": {}, "runs": [],
                    "provenance": provenance or {}}
        s = cls(path, manifest)
        try:
            with writing(path / "runs", "cannot create the session"):
                (path / "runs").mkdir(exist_ok=True)
            atomic_write_json(path / SUMMARY, {"runs": []})
            s._save_manifest()
        except BaseException:
            s.remove_new(made)
            raise
        return s

    def remove_new(self, folder_too: bool) -> None:
        """Undo ``create`` of a session no run was recorded in (a full disk): its files, and the
        folder if ``create`` made it; a session with runs is left as it is."""
        if self.manifest["runs"]:
            return
        for name in (MANIFEST, SUMMARY, ".lock", RESERVE, DATASET, MODEL):
            with contextlib.suppress(OSError):
                (self.path / name).unlink()
        for folder in ((self.path / "runs", self.path) if folder_too else (self.path / "runs",)):
            with contextlib.suppress(OSError):
                folder.rmdir()  # only if empty: nothing but what create made

    @classmethod
    def open(cls, path: str | Path) -> Session:
        path = Path(path)
        s = cls(path, cls._read_manifest(path))
        s._mark_stale_runs()
        return s

    @staticmethod
    def _read_manifest(path: Path, formats: tuple[int, ...] = (FORMAT,)) -> dict:
        mpath = path / MANIFEST
        try:
            if not path.exists():
                raise UserError(f"{path}: no such session (create one with `selfid explore --session {path}`)")
            if not path.is_dir():
                raise UserError(f"{path}: not a folder, not a session")
            if not mpath.exists():
                raise UserError(f"{path}: not a selfid session (no {MANIFEST})")
            with open(mpath, "rb") as f:
                data = f.read(MAX_MANIFEST + 1)
        except OSError as exc:
            raise UserError(f"{mpath}: cannot read: {reason(exc)}") from None
        if len(data) > MAX_MANIFEST:
            raise UserError(f"{mpath}: larger than {MAX_MANIFEST >> 20} MB, not a selfid manifest")
        try:
            manifest = json.loads(data.decode("utf-8"))
        except UnicodeDecodeError:
            raise UserError(f"{mpath}: not text (not UTF-8), not a selfid manifest") from None
        except (ValueError, RecursionError) as exc:
            raise UserError(f"{mpath}: unreadable manifest: {str(exc).splitlines()[0]}") from None
        manifest = check_manifest(manifest, mpath, formats)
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
    def _read_artifact(self, name: str, decode: Any) -> tuple[Any, dict]:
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
            return decode(data), {**applies, "sha256": digest}
        except ValueError as exc:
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
        lines = len(self._journal()) if journal_lines is None else journal_lines
        blobs: dict[str, tuple[bytes, dict[str, Any]]] = {
            DATASET: (modelfile.dataset_bytes(dataset.to_arrays()), {"points": len(dataset), "journal_lines": lines})}
        if model is not None:
            blobs[MODEL] = (modelfile.model_bytes(model), {"points": getattr(model, "n_points_", None)})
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
        arrays, entry = self._read_artifact(DATASET, modelfile.dataset_arrays)
        folded = entry.get("journal_lines", 0)
        if isinstance(folded, bool) or not isinstance(folded, int) or folded < 0:
            raise UserError(f"{self.path / MANIFEST}: artifacts.{DATASET}.journal_lines is {folded!r}; the manifest is damaged")
        return (None if arrays is None else modelfile.checked_dataset(arrays, self.setup, self.path / DATASET)), folded

    def _journal(self) -> list[journal.Point]:
        return journal.read_points(self.path / journal.JOURNAL, int(self.setup["control_dim"]))

    def _journal_after_snapshot(self) -> tuple[Dataset | None, list[journal.Point]]:
        saved, folded = self._snapshot()
        points = self._journal()
        if len(points) < folded:  # the snapshot holds lines the journal no longer has
            raise UserError(f"{self.path / journal.JOURNAL}: {len(points)} lines, but {DATASET} was saved with the "
                            f"first {folded}: the journal was cut short or replaced; restore it from a backup")
        return saved, points[folded:]

    def unsaved_points(self) -> list[journal.Point]:
        """The journal's points that dataset.npz does not hold (runs that never saved)."""
        return self._journal_after_snapshot()[1]

    def load_dataset(self) -> Dataset | None:
        """D: the saved snapshot and every journal point after it (None: no point yet)."""
        saved, tail = self._journal_after_snapshot()
        if not tail:
            return saved
        return journal.extend(saved, tail, int(self.setup["control_dim"]))

    def load_model(self) -> ManipulationModel | None:
        model, _ = self._read_artifact(MODEL, modelfile.model_from_bytes)
        if model is None:
            return None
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
            self.manifest = self._read_manifest(self.path, self.formats)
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
        """Register a run (status 'running') and return its entry, with the log path. First the
        room its final record needs is reserved (``.reserve``): on a disk that fills up during the
        run, ``end_run`` frees it to record the run's status truthfully."""
        n = self.next_run_id()
        name = f"{n:03d}-{command}"
        run = {"id": n, "name": name, "command": command, "started": now(), "finished": None,
               "status": "running", "pid": os.getpid(), "log": f"runs/{name}.mcap", "info": info}
        size = len(json.dumps(self.manifest)) + len(json.dumps(info))
        reserve(self.path / RESERVE, 4 * size + (256 << 10))  # the manifest and the summary, twice over
        self.manifest["runs"].append(run)
        try:
            self._save_manifest()
        except StorageError:
            self.manifest["runs"].pop()
            release(self.path / RESERVE)
            raise
        sync_folder(self.path)  # on record before the run does anything: after a power loss it reads 'crashed'
        return run

    def log_path(self, run: dict) -> Path:
        return self.path / run["log"]

    def journal(self, run: dict) -> journal.JournalWriter:
        """The writer of the dataset points ``run`` makes."""
        return journal.JournalWriter(self.path / journal.JOURNAL, int(run["id"]), int(self.setup["control_dim"]))

    def end_run(self, run: dict, status: str, metrics: dict) -> None:
        """Record how the run ended: the manifest, then the summary; on a full disk the room
        ``begin_run`` reserved is freed for them."""
        run["status"] = status
        run["finished"] = now()
        run["metrics"] = metrics
        try:
            self._save_manifest()
        except StorageError:
            if not release(self.path / RESERVE):
                raise
            self._save_manifest()
        try:
            self._save_summary(run, status, metrics)
        except StorageError:
            if not release(self.path / RESERVE):
                raise
            self._save_summary(run, status, metrics)
        release(self.path / RESERVE)

    def _save_summary(self, run: dict, status: str, metrics: dict) -> None:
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
