"""A sweep stopped from outside: its workers end with it (even when it is killed with -9), cells in
flight are recorded 'interrupted' with their logs finished, and the sweep run again completes
every cell once."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import blocking
import pytest

from selfid_cli.store.session import Session, pid_alive


def _sweep_files(tmp_path: Path, block_after: int) -> tuple[Path, Path]:
    (tmp_path / "sitecustomize.py").write_text("import toybackend  # noqa: F401 - registers the toy backend\n")
    cfg, marker = blocking.toy_config(tmp_path, block_after=block_after)
    (tmp_path / "line.yaml").write_text("keypoints:\n  - [1.5, 0.0]\n")
    exp = tmp_path / "exp.yaml"
    exp.write_text(f"name: stoppable\nout: {tmp_path / 'out'}\nn_jobs: 2\nconfig: {cfg}\n"
                   f"grid:\n  trajectory: [{tmp_path / 'line.yaml'}]\n  initial: [6]\n  sigma: [0.05, 0.1, 0.2]\n")
    return exp, marker


def _start(tmp_path: Path, exp: Path) -> subprocess.Popen:
    env = blocking.env()
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env["PYTHONPATH"]])  # sitecustomize: workers know the toy
    return subprocess.Popen([sys.executable, "-m", "selfid_cli", "sweep", str(exp), "-q"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _running_cells(out: Path, marker: Path, n: int, proc, timeout: float = 300) -> list[dict]:
    """Wait until ``n`` cells wait in their plants (each appends its worker's pid to the marker),
    and return their runs."""
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None:
        waiting = {int(x) for x in marker.read_text().split()} if marker.exists() else set()
        if len(waiting) >= n:
            runs = [Session.last_run(c) for c in sorted((out / "cells").glob("*"))]
            running = [r for r in runs if r and r["status"] == "running" and r["pid"] in waiting]
            assert len(running) >= n, runs
            return running
        time.sleep(0.05)
    raise AssertionError(proc.communicate(timeout=30) if proc.poll() is not None else "cells never started")


def _rerun_completes(tmp_path: Path, exp: Path) -> None:
    blocking.toy_config(tmp_path, block_after=0)  # the same config file, no longer blocking
    proc = _start(tmp_path, exp)
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, out + err
    summary = json.loads((tmp_path / "out" / "sweep.json").read_text())
    names = [r["cell"]["name"] for r in summary["results"]]
    assert len(names) == len(set(names)) == 3
    assert {r["status"] for r in summary["results"]} <= {"finished", "step_budget"}
    for cell in (tmp_path / "out" / "cells").iterdir():
        runs = json.loads((cell / "manifest.json").read_text())["runs"]
        assert len(runs) == 1 and runs[0]["status"] in ("finished", "step_budget")  # each cell once


def test_a_sweep_killed_with_9_takes_its_workers_with_it(tmp_path):
    exp, marker = _sweep_files(tmp_path, block_after=4)
    proc = _start(tmp_path, exp)
    running = _running_cells(tmp_path / "out", marker, 2, proc)
    workers = [r["pid"] for r in running]
    assert all(pid_alive(p) for p in workers) and proc.pid not in workers
    proc.send_signal(signal.SIGKILL)
    proc.communicate()
    t0 = time.time()
    while any(pid_alive(p) for p in workers) and time.time() - t0 < 5.0:
        time.sleep(0.1)
    assert not any(pid_alive(p) for p in workers), f"workers alive {time.time() - t0:.1f} s after the kill"
    for cell in (tmp_path / "out" / "cells").iterdir():  # what they were doing is recorded as stopped
        run = Session.last_run(cell)
        assert run is None or run["status"] in ("interrupted", "crashed"), run
    _rerun_completes(tmp_path, exp)


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_stopped_sweep_records_its_cells_in_flight_as_interrupted(tmp_path, sig, code):
    exp, marker = _sweep_files(tmp_path, block_after=4)
    proc = _start(tmp_path, exp)
    running = _running_cells(tmp_path / "out", marker, 2, proc)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == code, out + err
    assert "Traceback" not in err
    for r in running:
        cell = Path(r["info"]["session"])
        run = Session.last_run(cell)
        assert run["status"] == "interrupted", run
        from selfid_cli.logs.writer import read_log
        assert read_log(cell / run["log"])["summary"][0]["status"] == "interrupted"  # the log was finished
    summary = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert summary["stopped_by"] == signal.Signals(sig).name.replace("SIGINT", "Ctrl-C")
    statuses = sorted(x["status"] for x in summary["results"])
    assert statuses == ["interrupted", "interrupted", "not run"], statuses
    t0 = time.time()  # the workers end with the sweep (loky may keep idle ones a moment)
    while any(pid_alive(x["pid"]) for x in running) and time.time() - t0 < 5.0:
        time.sleep(0.1)
    assert not any(pid_alive(x["pid"]) for x in running)
    _rerun_completes(tmp_path, exp)


def test_a_sweep_whose_cells_cannot_run_exits_1(toy, tmp_path, cli, monkeypatch):
    from selfid_cli.experiments import sweep
    exp, _ = _sweep_files(tmp_path, block_after=0)
    exp.write_text(exp.read_text().replace("n_jobs: 2", "n_jobs: 1"))  # in this process

    def broken(cell, experiment):
        def deeper(n):  # raised some frames down, as a bug in the core would be
            if n == 0:
                raise RuntimeError(f"cell {cell.name} cannot be planned")
            return deeper(n - 1)
        return deeper(4)
    monkeypatch.setattr(sweep, "_plan", broken)
    code, out, err = cli("sweep", exp, "-q")
    assert code == 1, out + err
    assert out.count("error in ") == 3 and "cannot be planned" in out
    # sweep.json keeps where each broke: the innermost frames, down to the raise
    results = json.loads((tmp_path / "out" / "sweep.json").read_text())["results"]
    assert all("in broken" in r["traceback"] and 'raise RuntimeError(f"cell' in r["traceback"] for r in results)
