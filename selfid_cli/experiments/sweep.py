"""`selfid sweep EXPERIMENT.yaml`: an experiment grid, each cell an ordinary session.

An experiment file (see configs/experiments/ and docs/experiments.md)::

    name: exp2_sigma
    out: runs/exp2                 # output folder, relative to the current directory
    n_jobs: 2                      # parallel processes
    backend: loky                  # optional: ray, dask, or any joblib backend (default: the caller's, else loky)
    grid:                          # ordinary cells: explore (initial actions) then trace
      variant: [default]
      object: [orange_cube]
      trajectory: [triangle, square, pi, spiral]
      initial: [20]
      sigma: [0.02, 0.05, 0.1]
      repeats: 5                   # seeds seed0 .. seed0 + repeats - 1
    transfer:                      # optional: cells that start from a source session's model
      source_object: orange_cube
      source_initial: 25
      objects: [pill_bottle, apple]
      trajectory: [square]
      repeats: 4

Cells run in parallel through joblib on this machine, or on a Ray or Dask cluster
(``backend: ray|dask``, selfid_cli/experiments/engines.py, docs/experiments.md); the longest cells (``experiment.estimated_seconds``) start first. The
sweep is resumable: a cell whose session already holds a completed run is skipped; a cell that
failed (lost grasp, step budget) is recorded with its reason and the sweep goes on. Each cell writes its own MCAP log; ``selfid report OUT`` rebuilds
every figure from those logs alone.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import shutil
import signal
import threading
import time
import traceback
from pathlib import Path

from selfid_cli.core.records import RunStatus
from selfid_cli.errors import UserError
from selfid_cli.experiments import engines
from selfid_cli.experiments.spec import (
    Cell,
    Experiment,
    cell_estimates,
    cell_folder,
    cells,
    load_experiment,
    longest_first,
    variant_config,
)
from selfid_cli.runs import signals
from selfid_cli.runs.lifecycle import execute
from selfid_cli.store.durable import atomic_write_json, writing
from selfid_cli.store.session import Session

__all__ = ["Cell", "Experiment", "cells", "load_experiment", "run_cell", "run_sweep", "summary_lines"]

# A cell's status is its run's RunStatus, or one of these two for a cell with no run of its own:
NOT_RUN = "not run"  # a cell the sweep did not start (it was stopped first)
ERROR = "error"      # a cell that could not run (an exception outside the run, a folder in use)
BROKEN = (ERROR, RunStatus.FAILED)  # cells that could not run: no outcome of the algorithm (exit 1)


def _completed_run(folder: Path) -> dict | None:
    """The last run of a cell's session, if it completed (finished or failed for a reason)."""
    run = Session.last_run(folder)
    if run is not None and RunStatus(run.get("status", RunStatus.CRASHED)).completed:
        return run
    return None


def _skipped(cell: Cell, out: str | Path) -> dict | None:
    folder = cell_folder(out, cell)
    run = _completed_run(folder)
    if run is None:
        return None
    return {"cell": cell.info(), "session": str(folder), "status": run["status"], "metrics": run.get("metrics", {}),
            "log": str(folder / run["log"]), "skipped": True, "seconds": 0.0}


class _Worker:
    """This process as a sweep's worker: set up on its first cell."""

    parent: int | None = None      # the sweep's main process
    sweep: str = ""                # the sweep its last cell belonged to
    stopping: tuple[int, str] | None = None   # (signal, sweep): that sweep's cells are not run here


def _stop_worker(signum: int) -> None:
    if _Worker.stopping is None or _Worker.stopping[1] != _Worker.sweep:
        _Worker.stopping = (signum, _Worker.sweep)


def _watch_parent(parent: int) -> None:
    """End this worker with its sweep: once the sweep's process is gone (even killed with -9),
    stop the cell in flight as SIGTERM does (saved, log finished), then exit."""
    while os.getppid() == parent:
        time.sleep(0.2)
    _stop_worker(signal.SIGTERM)
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(3.0)  # the cell in flight has this long to save
    os._exit(128 + signal.SIGTERM)


def _worker_setup(parent: int | None) -> None:
    if parent is None or parent == os.getpid() or _Worker.parent == parent:
        return
    _Worker.parent = parent
    signals.install()
    signals.set_mode("note")  # between cells a signal only stops the worker's next cells
    signals.add_listener(_stop_worker)
    if os.getppid() == parent:  # a local worker (loky, multiprocessing): its life is the sweep's
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True, name="selfid-parent-watch").start()


def run_cell(cell: Cell, exp: Experiment, parent: int | None = None, sweep: str = "") -> dict:
    """Run one cell in this process; never raises (a failure, an interruption is a result).

    parent: the sweep's process, when this runs in one of its workers; sweep: which run of the
    sweep this cell belongs to (a stop applies to the rest of its cells)."""
    out = exp.out
    folder = cell_folder(out, cell)
    t0 = time.perf_counter()
    base = {"cell": cell.info(), "session": str(folder)}
    _worker_setup(parent)
    _Worker.sweep = sweep
    if _Worker.stopping is not None and _Worker.stopping[1] == sweep:
        return {**base, "status": NOT_RUN, "reason": f"the sweep was stopped ({signals.name(_Worker.stopping[0])})",
                "skipped": False, "seconds": 0.0}
    done = _skipped(cell, out)
    if done is not None:
        return done
    live = Session.last_run(folder)
    if live is not None and live.get("status") == RunStatus.RUNNING:
        return {**base, "status": ERROR, "reason": f"in use by a live process (pid {live.get('pid')}): another "
                "sweep on this folder?", "skipped": False, "seconds": 0.0}
    if folder.exists():
        shutil.rmtree(folder)  # an incomplete cell (crashed or interrupted run): start it again
    try:
        with signals.mode("raise"):
            plan = _plan(cell, exp)
            oc = execute(plan)
        return {**base, "status": oc.status, "metrics": oc.metrics, "log": str(oc.log),
                "skipped": False, "seconds": time.perf_counter() - t0}
    except (KeyboardInterrupt, signals.Terminated) as exc:  # stopped before its run began
        _stop_worker(signals.signum_of(exc) or signal.SIGTERM)
        return {**base, "status": RunStatus.INTERRUPTED, "reason": "stopped before it started", "skipped": False,
                "seconds": time.perf_counter() - t0}
    except Exception as exc:  # a broken cell must not stop the sweep
        return {**base, "status": ERROR, "reason": f"{type(exc).__name__}: {exc}",
                # the innermost frames: where it broke (a positive limit kept the sweep's own)
                "traceback": traceback.format_exc(limit=-6), "skipped": False, "seconds": time.perf_counter() - t0}


def _plan(cell: Cell, exp: Experiment):
    """The RunPlan of a cell, its runs marked as the experiment's. The cell's configuration is
    its variant under its condition, then its axes (experiments/axes.py); the axes are passed
    as the request's overrides, so each run records them."""
    import dataclasses as dc

    from selfid_cli.runs import plan as app
    from selfid_cli.runs.requests import ExploreRequest, TraceRequest, TransferRequest

    folder = str(cell_folder(exp.out, cell))
    cfg = variant_config(exp, cell.variant, exp.config, condition=cell.condition)
    common = {"config": cfg, "seed": cell.seed, "condition": cell.condition, "overrides": dict(cell.axes)}
    mode = cell.mode or None
    if cell.kind == "source":
        plan = app.plan_explore(ExploreRequest(session=folder, object=cell.object, initial=cell.initial, **common))
    elif cell.kind == "transfer":
        assert cell.source is not None and cell.trajectory is not None
        src = Path(exp.out) / "sources" / cell.source
        plan = app.plan_transfer(TransferRequest(source=str(src), session=folder, object=cell.object,
                                                 trajectory=cell.trajectory, mode=mode, **common))
    else:
        assert cell.trajectory is not None
        plan = app.plan_trace(TraceRequest(trajectory=cell.trajectory, session=folder, object=cell.object,
                                           initial=cell.initial, create=True, mode=mode, **common))
    return dc.replace(plan, info=dc.replace(plan.info, experiment=exp.name))


@dataclasses.dataclass
class SweepResult:
    experiment: Experiment
    out: Path
    results: list
    seconds: float
    stopped_by: int | None = None   # the signal that stopped the sweep


def _local_children() -> list[int]:
    """The processes whose parent is this one (Linux /proc; none elsewhere)."""
    me, kids = os.getpid(), []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if len(fields) > 1 and int(fields[1]) == me and fields[0] != "Z":
            kids.append(int(stat.parent.name))
    return kids


class _Stop:
    """The sweep's main process on a signal: note it, and pass SIGTERM to the workers, which stop
    their cells in flight cleanly and run no more; the results then come back as usual."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self.sweep = f"{os.getpid()}-{time.time_ns()}"

    def __call__(self, signum: int) -> None:
        if self.signum is not None:
            return
        self.signum = signum
        _Worker.sweep = self.sweep
        _stop_worker(signum)  # cells run in this process (n_jobs 1) stop too
        for pid in _local_children():
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGTERM)


def _run_all(todo: list[Cell], exp: Experiment, jobs: int, bar, task, stop: _Stop) -> list[dict]:
    results = []
    pending = []
    for c in todo:  # finished cells are skipped here, without starting a worker
        done = _skipped(c, exp.out)
        if done is None:
            pending.append(c)
        else:
            results.append(done)
            if bar is not None:
                bar.advance(task)
    todo = pending
    if not todo or stop.signum is not None:
        return results + [_not_run(c, exp, stop) for c in todo]
    seen: set[str] = set()
    try:
        for res in engines.run(run_cell, [(c, exp, os.getpid(), stop.sweep) for c in todo], exp.backend, jobs,
                               str(exp.out), lambda: stop.signum is not None):
            results.append(res)
            seen.add(res["cell"]["name"])
            if bar is not None:
                bar.advance(task)
    except engines.EngineError:
        raise
    except Exception as exc:  # a worker died (killed from outside): what ran is on disk
        if stop.signum is None:
            raise UserError(f"the sweep lost a worker ({type(exc).__name__}: {exc}); run it again to resume") from None
    return results + [_not_run(c, exp, stop) for c in todo if c.name not in seen]


def _not_run(cell: Cell, exp: Experiment, stop: _Stop) -> dict:
    folder = cell_folder(exp.out, cell)
    run = Session.last_run(folder)  # a cell its worker stopped may have been recorded meanwhile
    status = run.get("status") if run is not None else NOT_RUN
    return {"cell": cell.info(), "session": str(folder), "status": status, "skipped": False, "seconds": 0.0,
            "reason": f"the sweep was stopped ({signals.name(stop.signum) if stop.signum else 'a worker died'})"}


def run_sweep(experiment: str, jobs: int | None = None, console=None, progress: bool = True) -> SweepResult:
    exp, path = load_experiment(experiment)
    out = Path(exp.out)
    with writing(out, "cannot create the sweep's folder"):
        out.mkdir(parents=True, exist_ok=True)
    sources, todo = cells(exp)
    n_jobs = jobs if jobs is not None else exp.n_jobs
    t0 = time.perf_counter()
    bar = task = None
    ctx = None
    if progress and console is not None:
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )
        ctx = Progress(TextColumn(exp.name), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                       TimeRemainingColumn(), console=console)
        bar = ctx.__enter__()
        task = bar.add_task(exp.name, total=len(sources) + len(todo))
    stop = _Stop()
    estimate = cell_estimates(exp)
    try:
        with signals.mode("note, then raise"), signals.listen(stop):  # the longest cells first
            results = _run_all(longest_first(sources, estimate), exp, n_jobs, bar, task, stop)
            results += _run_all(longest_first(todo, estimate), exp, n_jobs, bar, task, stop)
    finally:
        if ctx is not None:
            ctx.__exit__(None, None, None)
    seconds = time.perf_counter() - t0
    order = {c.name: i for i, c in enumerate(sources + todo)}
    results.sort(key=lambda r: order.get(r["cell"]["name"], 0))
    atomic_write_json(out / "sweep.json", {"experiment": dataclasses.asdict(exp), "file": str(path),
                                           "seconds": seconds, "n_jobs": n_jobs, "results": results,
                                           "stopped_by": signals.name(stop.signum) if stop.signum else None})
    return SweepResult(exp, out, results, seconds, stop.signum)


def summary_lines(res: SweepResult) -> list[str]:
    from collections import Counter
    ran = [r for r in res.results if not r.get("skipped")]
    counts = Counter(r["status"] for r in res.results)
    lines = [f"{res.experiment.name}: {len(res.results)} cells ({len(ran)} run, {len(res.results) - len(ran)} already done) "
             f"in {res.seconds:.1f} s -> {res.out}"]
    lines.append("  " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    if res.stopped_by is not None:
        lines.append(f"  stopped by {signals.name(res.stopped_by)}: the cells in flight were saved as interrupted; "
                     "run the sweep again to finish it")
    for r in res.results:
        if r["status"] == ERROR:
            lines.append(f"  error in {r['cell']['name']}: {r['reason']}")
    lines.append(f"  figures: selfid report {res.out} --out {res.out / 'report'}")
    return lines
