"""A `selfid` command in a subprocess whose toy plant waits at a known step (tests/toybackend.py),
so that a test can signal it there instead of racing it."""

import os
import subprocess
import sys
import time
from pathlib import Path

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
FAST = "algorithm: {model: {restarts: 0}}\n"  # one GP optimizer start: the fits take a fraction of the time


def env() -> dict:
    """This interpreter's environment, importing the toy backend and this checkout's selfid_cli
    (not whatever an editable install elsewhere points to)."""
    path = [str(TESTS), str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    return {**os.environ, "PYTHONUNBUFFERED": "1", "PYTHONPATH": os.pathsep.join(path)}


def toy_config(tmp_path: Path, block_after: int = 0, name: str = "toy.yaml") -> tuple[Path, Path]:
    """A config file for the toy backend whose plant waits after ``block_after`` steps (0: never),
    and the marker file it writes its pid to then."""
    marker = tmp_path / f"{name}.waiting"
    cfg = tmp_path / name
    cfg.write_text(f"backend: toy\ntoy: {{block_after: {block_after}, marker: {marker}}}\n{FAST}")
    return cfg, marker


def start(args: list, marker: Path, timeout: float = 300) -> subprocess.Popen:
    """`selfid ARGS...` in a subprocess, returned once its plant waits (the marker holds its pid)."""
    proc = subprocess.Popen([sys.executable, "-c", "import toybackend; from selfid_cli.cli.main import main; main()",
                             *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env(), text=True)
    deadline = time.time() + timeout
    while not (marker.exists() and marker.read_text()) and proc.poll() is None and time.time() < deadline:
        time.sleep(0.01)
    assert marker.exists() and marker.read_text(), proc.communicate()
    return proc
