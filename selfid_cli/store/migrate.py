"""`selfid session migrate`: a session of format 1 (joblib files) into format 2 (array files).

Format 1 saved the dataset and the models as joblib pickles, whose loading can run any code a
file names; no command loads them. This one converts them on request, reading each file only
after its sha256 matches the manifest's and through ``modelfile.legacy_load`` (numpy arrays and
selfid's model classes only: a file naming anything else is refused before any of it is built).
The new files are written and checked to load, then the manifest is committed (format 2, the
setup's hash), then the old files are removed: a crash leaves either the old session or the new.
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path

from selfid_cli.core.model import Dataset, ManipulationModel
from selfid_cli.errors import UserError
from selfid_cli.store import modelfile
from selfid_cli.store.durable import atomic_write_bytes, atomic_write_json, now, sha256, sync_folder, writing
from selfid_cli.store.manifest import FORMAT, MANIFEST, setup_sha256
from selfid_cli.store.session import DATASET, MODEL, Session

_OLD = {"dataset.joblib": DATASET, "model.joblib": MODEL}


def _convert(path: Path, name: str, entry: dict, control_dim: int) -> bytes:
    where = path / name
    try:
        data = where.read_bytes()
    except OSError as exc:
        raise UserError(f"{where}: cannot read: {exc.strerror or exc}") from None
    if sha256(data) != entry.get("sha256"):
        raise UserError(f"{where}: contents do not match the hash in {MANIFEST} (modified or corrupt); not converted")
    try:
        obj = modelfile.legacy_load(data)
    except (pickle.UnpicklingError, ValueError, EOFError, KeyError, TypeError, AttributeError, IndexError) as exc:
        raise UserError(f"{where}: not converted: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") \
            from None
    try:
        if name == "model.joblib":
            if not isinstance(obj, ManipulationModel):
                raise ValueError("not a selfid model")
            out = modelfile.model_bytes(obj)
            modelfile.model_from_bytes(out)  # it loads as the new format
            return out
        if not isinstance(obj, dict) or not {"U", "dZ", "phase"} <= set(obj):
            raise ValueError("not a selfid dataset")
        d = Dataset.from_arrays(obj)
        if d.U.ndim != 2 or d.U.shape[1] != control_dim:
            raise ValueError(f"controls of shape {d.U.shape}, the session has {control_dim}")
        out = modelfile.dataset_bytes(d.to_arrays())
        modelfile.dataset_arrays(out)
        return out
    except (ValueError, TypeError, AttributeError, KeyError) as exc:
        raise UserError(f"{where}: not converted: {exc}") from None


def migrate(path: str | Path) -> list[str]:
    """Convert the session at ``path``; returns what was done, a line each."""
    path = Path(path)
    s = Session(path, Session._read_manifest(path, formats=(1, FORMAT)))
    if s.manifest["format"] == FORMAT:
        raise UserError(f"{path}: already a session of format {FORMAT}; nothing to migrate")
    s.formats = (1, FORMAT)
    done = []
    with s.lock():
        manifest = s.manifest
        arts = manifest["artifacts"]
        new: dict[str, tuple[bytes, dict]] = {}
        for old, name in _OLD.items():
            if isinstance(arts.get(old), dict):
                new[name] = (_convert(path, old, arts[old], manifest["setup"]["control_dim"]), arts[old])
        for name, (data, _) in new.items():
            atomic_write_bytes(path / name, data)
        sync_folder(path)
        for old, name in _OLD.items():
            entry = arts.pop(old, None)
            if name in new and isinstance(entry, dict):
                keep = {k: v for k, v in entry.items() if k in ("points", "journal_lines")}
                arts[name] = {"sha256": sha256(new[name][0]), "bytes": len(new[name][0]), "written": now(), **keep}
                done.append(f"{path / old} -> {path / name}")
        manifest["format"] = FORMAT
        manifest["setup_sha256"] = setup_sha256(manifest["setup"])
        manifest.setdefault("provenance", {})["migrated"] = {"from_format": 1, "at": now()}
        atomic_write_json(path / MANIFEST, json.loads(json.dumps(manifest)))
        sync_folder(path)
        for old in _OLD:
            if (path / old).exists():
                with writing(path / old, "cannot remove"):
                    (path / old).unlink()
    return done or [f"{path}: no dataset or model yet; the manifest is now format {FORMAT}"]
