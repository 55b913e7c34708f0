"""The session's manifest.json: its format, its checks, the setup's hash (store/session.py)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from selfid_cli.errors import UserError
from selfid_cli.store.durable import sha256

FORMAT = 2  # 1: dataset and model as joblib pickles (`selfid session migrate` converts them)
MANIFEST = "manifest.json"
MAX_MANIFEST = 64 << 20  # bytes: a manifest of 10^5 runs is ~50 MB; more is not a manifest
_SHAPE: dict[str, type] = {"setup": dict, "runs": list, "artifacts": dict, "config": dict}
_SETUP_TYPES: dict[str, type] = {"backend": str, "control_dim": int, "pom_dims": int, "object": str}


def setup_sha256(setup: dict) -> str:
    return sha256(json.dumps(setup, sort_keys=True).encode())


def check_manifest(manifest: Any, mpath: Path, formats: tuple[int, ...] = (FORMAT,)) -> dict:
    if not isinstance(manifest, dict):
        raise UserError(f"{mpath}: not a selfid manifest (expected a JSON object)")
    if manifest.get("format") == 1 and 1 not in formats:
        raise UserError(f"{mpath.parent}: a session of format 1, whose joblib files could run code when loaded; "
                        f"convert it with `selfid session migrate {mpath.parent}` (only a session you trust)")
    if manifest.get("format") not in formats:
        raise UserError(f"{mpath}: unknown session format {manifest.get('format')!r}")
    for key, tp in _SHAPE.items():
        if not isinstance(manifest.get(key), tp):
            raise UserError(f"{mpath}: '{key}' is missing or not a {'mapping' if tp is dict else 'list'}; "
                            "the manifest is damaged")
    setup = manifest["setup"]
    for key, tp in _SETUP_TYPES.items():
        if key not in setup:
            raise UserError(f"{mpath}: setup.{key} is missing; the manifest is damaged")
        if not isinstance(setup[key], tp) or isinstance(setup[key], bool):
            raise UserError(f"{mpath}: setup.{key} is {setup[key]!r}, not {'a string' if tp is str else 'an integer'}; "
                            "the manifest is damaged")
    if not 1 <= setup["control_dim"] <= 16 or setup["pom_dims"] not in (2, 3):
        raise UserError(f"{mpath}: setup: {setup['control_dim']} controls and {setup['pom_dims']}-D POM motions "
                        "is no plant's (1-16 controls, 2 or 3 dimensions); the manifest is damaged")
    recorded = manifest.get("setup_sha256")
    if recorded is not None and recorded != setup_sha256(setup):
        raise UserError(f"{mpath}: the setup (backend, object, dimensions, profile) does not match setup_sha256: "
                        "it was edited; a session's setup cannot change (start a new session)")
    for i, run in enumerate(manifest["runs"]):
        if not isinstance(run, dict) or not {"id", "name", "status", "log"} <= set(run):
            raise UserError(f"{mpath}: runs[{i}] is not a run entry; the manifest is damaged")
    return manifest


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
