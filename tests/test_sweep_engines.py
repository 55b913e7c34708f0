"""Sweeps on Ray and on Dask (selfid_cli/experiments/engines.py): a few cells on a cluster started
apart from the sweep (its own processes, on loopback, reached by address as a real cluster is),
with the same results as loky's; and the causes named when an engine cannot run."""

import importlib.util
import json
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from selfid_cli.experiments import engines
from selfid_cli.experiments.sweep import run_sweep

CLEAN = ("time", "second")  # timings differ from run to run; everything else must not


def _experiment(d: Path, backend: str) -> Path:
    (d / "short.yaml").write_text("keypoints:\n  - [1.5, 0.0]\n  - [1.5, 1.5]\n")
    f = d / f"{backend}.yaml"
    f.write_text(f"""name: engines
out: out_{backend}
n_jobs: 2
backend: {backend}
grid:
  object: [orange_cube]
  trajectory: [{d / 'short.yaml'}]
  initial: [6, 8]
  sigma: [0.1]
  repeats: 2
""")
    return f


def _results(d: Path, backend: str) -> dict:
    res = json.loads((d / f"out_{backend}" / "sweep.json").read_text())["results"]
    return {r["cell"]["name"]: (r["status"], {k: v for k, v in r["metrics"].items() if not any(c in k for c in CLEAN)})
            for r in res}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The same cells run locally (loky, 2 processes), relative to the sweep's working folder."""
    d = tmp_path_factory.mktemp("engines")
    cwd = os.getcwd()
    os.chdir(d)
    try:
        run_sweep(str(_experiment(d, "loky")), progress=False)
    finally:
        os.chdir(cwd)
    ref = _results(d, "loky")
    assert len(ref) == 4 and all(status == "finished" for status, _ in ref.values())
    return d, ref


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(cmd: list[str], ready: str, log: Path, env: dict | None = None) -> subprocess.Popen:
    """A cluster process in a process group of its own, once its log says ``ready``."""
    out = log.open("w")
    proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, start_new_session=True, env=env)
    import time
    deadline = time.monotonic() + 120
    while ready not in log.read_text():
        if proc.poll() is not None or time.monotonic() > deadline:
            _stop(proc)
            pytest.fail(f"{cmd[:3]} did not start: {log.read_text()[-2000:]}")
        time.sleep(0.2)  # polling the log for the event, with a deadline
    return proc


def _stop(proc: subprocess.Popen) -> None:
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            continue
    try:
        os.killpg(proc.pid, signal.SIGKILL)  # what the group's leader left behind
    except ProcessLookupError:
        pass


def _sweep_in(d: Path, backend: str, env: dict) -> None:
    """`selfid sweep` in a process of its own, pointed at the cluster by ``env`` as a user does."""
    res = subprocess.run([sys.executable, "-m", "selfid_cli", "sweep", str(_experiment(d, backend)), "-q"], cwd=d,
                         env={**os.environ, **env}, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "finished 4" in res.stdout


def test_a_sweep_on_a_dask_cluster_gives_the_local_results(reference, tmp_path):
    pytest.importorskip("distributed")
    d, ref = reference
    sched = tmp_path / "scheduler.json"
    py = [sys.executable, "-m"]
    scheduler = _start([*py, "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(_free_port()),
                        "--scheduler-file", str(sched), "--no-dashboard"], "Scheduler at", tmp_path / "scheduler.log")
    workers = None
    try:
        workers = _start([*py, "distributed.cli.dask_worker", "--scheduler-file", str(sched), "--host", "127.0.0.1",
                          "--nworkers", "2", "--nthreads", "1", "--no-dashboard"], "Starting established connection",
                         tmp_path / "workers.log")
        _sweep_in(d, "dask", {"DASK_SCHEDULER_ADDRESS": json.loads(sched.read_text())["address"]})
        assert _results(d, "dask") == ref
        pids = {json.loads((c / "manifest.json").read_text())["runs"][0]["pid"] for c in (d / "out_dask" / "cells").iterdir()}
        assert os.getpid() not in pids  # the cells ran in the cluster's workers
    finally:
        if workers is not None:
            _stop(workers)
        _stop(scheduler)


def test_a_sweep_on_a_ray_cluster_gives_the_local_results(reference, tmp_path):
    if importlib.util.find_spec("ray") is None:
        pytest.skip("ray is not installed")
    d, ref = reference
    port = _free_port()
    env = {**os.environ, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}  # the head on loopback only
    head = _start([str(Path(sys.executable).parent / "ray"), "start", "--head", "--port", str(port), "--num-cpus", "2",
                   "--include-dashboard=false", "--disable-usage-stats", "--block"], "Ray runtime started",
                  tmp_path / "ray.log", env=env)
    try:
        _sweep_in(d, "ray", {"RAY_ADDRESS": f"127.0.0.1:{port}", "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"})
        assert _results(d, "ray") == ref
    finally:
        _stop(head)


def test_an_engine_that_cannot_run_names_why(tmp_path, monkeypatch, cli):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setitem(sys.modules, "ray", None)  # as if Ray were not installed
    code, _, err = cli("sweep", str(_experiment(tmp_path, "ray")), "-q")
    assert code == 2 and "backend ray: Ray is not installed here (pip install ray)" in err
    code, _, err = cli("sweep", str(_experiment(tmp_path, "no_such_backend")), "-q")
    assert code == 2 and "joblib backend no_such_backend cannot run the sweep" in err
    assert issubclass(engines.EngineError, Exception)


def test_a_joblib_backend_without_unordered_results_runs_the_sweep(tmp_path, monkeypatch, cli):
    """multiprocessing (as Ray's joblib backend) cannot hand results back as they finish: the
    sweep takes them at the end (it was 'the sweep lost a worker' before)."""
    # in a process of its own: forked from this one (multiprocessing forks), a worker inherits the
    # Ray and Dask tests' threads and their locks, and the pool once hung in this test's teardown
    f = _experiment(tmp_path, "multiprocessing")
    f.write_text(f.read_text().replace("initial: [6, 8]", "initial: [6]").replace("repeats: 2", "repeats: 1"))
    res = subprocess.run([sys.executable, "-m", "selfid_cli", "sweep", str(f), "-q"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "finished 1" in res.stdout
