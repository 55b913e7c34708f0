"""`selfid sweep EXPERIMENT.yaml`: an experiment grid, each cell an ordinary session.

An experiment file (see configs/experiments/ and docs/experiments.md)::

    name: exp2_sigma
    out: runs/exp2                 # output folder, relative to the current directory
    n_jobs: 2                      # parallel processes
    backend: loky                  # optional: any joblib backend (default: the caller's, else loky)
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

Cells run in parallel through joblib, so a Dask or Ray cluster runs a large grid with no new
code (docs/experiments.md). The sweep is resumable: a cell whose session already holds a
completed run is skipped; a cell that failed (lost grasp, step budget) is recorded with its
reason and the sweep goes on. Each cell writes its own MCAP log; ``selfid report OUT`` rebuilds
every figure from those logs alone.
"""

from __future__ import annotations

import dataclasses
import itertools
import shutil
import time
import traceback
from pathlib import Path
from typing import Literal

from joblib import Parallel, delayed, parallel_config

from selfid_cli.core.params import ParamError, param, params
from selfid_cli.core.records import RunStatus
from selfid_cli.errors import UserError
from selfid_cli.resources import resolve
from selfid_cli.session import Session, atomic_write_json
from selfid_cli.typedyaml import build, load_yaml


@params
class GridSpec:
    variant: tuple[str, ...] = param(default=("default",), help="algorithm variants: default, paper or one defined under 'variants'")
    object: tuple[str, ...] = param(default=("orange_cube",), help="objects (names or paths)")
    trajectory: tuple[str, ...] = param(default=("square",), help="trajectories (names or paths)")
    initial: tuple[int, ...] = param(default=(20,), help="initial exploratory actions", ge=2)
    sigma: tuple[float, ...] = param(default=(0.1,), help="MPC optimization scale, action units", ge=0)
    repeats: int = param(default=1, help="repeats of each cell (seeds seed0, seed0 + 1, ...)", ge=1)
    seed0: int = param(default=0, help="seed of the first repeat", ge=0)
    condition: tuple[str, ...] = param(default=("",), help="conditions defined under 'conditions' ('': none)")


@params
class TransferSpec:
    source_object: str = param(default="orange_cube", help="object the source models are explored on")
    source_initial: int = param(default=25, help="initial exploratory actions of the source sessions", ge=2)
    objects: tuple[str, ...] = param(default=("pill_bottle",), help="target objects")
    trajectory: tuple[str, ...] = param(default=("square",), help="trajectories traced on each target")
    variant: tuple[str, ...] = param(default=("default",), help="algorithm variants: default, paper or one defined under 'variants'")
    sigma: tuple[float, ...] = param(default=(0.1,), help="MPC optimization scale", ge=0)
    repeats: int = param(default=1, help="repeats (each with its own source session)", ge=1)
    seed0: int = param(default=0, help="seed of the first repeat", ge=0)
    condition: tuple[str, ...] = param(default=("",), help="conditions defined under 'conditions' ('': none)")


@params
class VariantSpec:
    """A named variant for this experiment: a preset plus algorithm overrides (an ablation)."""

    base: Literal["default", "paper"] = param(default="default", help="the preset it starts from")
    algorithm: dict = param(default_factory=dict, help="overrides of AlgorithmParams, as in a config file")


@params
class Experiment:
    name: str = param(help="experiment name")
    out: str = param(help="output folder (relative to the current directory)")
    description: str = param(default="", help="what the experiment shows")
    n_jobs: int = param(default=2, help="parallel jobs (-1: all cores)")
    backend: str | None = param(default=None, help="joblib backend (loky, multiprocessing, dask, ray, ...); default: the caller's, else loky")
    config: str | None = param(default=None, help="a run config file applied to every cell (see docs/configuration.md)")
    variants: dict[str, VariantSpec] = param(default_factory=dict, help="named variants (ablations) used by the grids")
    conditions: dict[str, dict] = param(default_factory=dict, help="named overrides of the plant's (or the algorithm's) "
                                        "settings, as in a config file, e.g. {no-friction: {sim: {effects: ...}}}")
    grid: GridSpec | None = param(default=None, help="ordinary cells")
    transfer: TransferSpec | None = param(default=None, help="transfer cells")

    def __post_init__(self):
        if self.grid is None and self.transfer is None:
            raise ParamError("grid", "give a grid, a transfer block, or both")
        if self.n_jobs == 0:
            raise ParamError("n_jobs", "must not be 0")


@dataclasses.dataclass(frozen=True)
class Cell:
    """One session to run. kind: 'trace' (explore then trace), 'source' (explore only) or 'transfer'."""

    kind: str
    name: str
    variant: str
    object: str
    trajectory: str | None
    initial: int
    sigma: float
    repeat: int
    seed: int
    source: str | None = None
    condition: str = ""

    def info(self) -> dict:
        return dataclasses.asdict(self)


def _fmt(x: float) -> str:
    return f"{x:g}".replace(".", "p")


def _stem(name: str) -> str:
    return Path(name).stem


def load_experiment(name_or_path: str) -> tuple[Experiment, Path]:
    path = resolve("experiments", name_or_path)
    doc = load_yaml(path)
    exp = build(Experiment, doc)
    from selfid_cli.config import VARIANTS
    for name in exp.variants:
        if name in VARIANTS:
            raise doc.error(("variants", name), f"{name!r} is a preset already; choose another name")
        _variant_config(exp, name, None, doc)  # validates the overrides now
    for key, block in (("grid", exp.grid), ("transfer", exp.transfer)):
        for v in (block.variant if block is not None else ()):
            if v not in VARIANTS and v not in exp.variants:
                raise doc.error((key, "variant"), f"unknown variant {v!r} (presets: {', '.join(VARIANTS)}; "
                                                  f"defined here: {', '.join(exp.variants) or 'none'})")
        for c in (block.condition if block is not None else ()):
            if c and c not in exp.conditions:
                raise doc.error((key, "condition"), f"unknown condition {c!r} (defined here: "
                                                    f"{', '.join(exp.conditions) or 'none'})")
    for c in exp.conditions:
        _variant_config(exp, "default", exp.config, doc, c)  # validates the overrides now
    # check every object and trajectory now, so a typo fails before anything runs
    from selfid_cli.plants import registry
    from selfid_cli.trajectory_file import load_trajectory
    cfg = _variant_config(exp, "default", exp.config)
    backend = registry.get(cfg.backend)
    for key, block in (("grid", exp.grid), ("transfer", exp.transfer)):
        if block is None:
            continue
        objs = block.object if isinstance(block, GridSpec) else (block.source_object, *block.objects)
        for o in objs:
            try:
                backend.check_object(cfg.plant, o)
            except UserError as exc:
                raise doc.error((key, "object" if key == "grid" else "objects"), str(exc)) from None
        for t in block.trajectory:
            try:
                load_trajectory(t)
            except UserError as exc:
                raise doc.error((key, "trajectory"), str(exc)) from None
    return exp, path


def _variant_config(exp: Experiment, variant: str, config: str | None, doc=None, condition: str = ""):
    """The RunConfig of a cell: its variant (a preset, or a named variant's preset + overrides)
    under its condition (overrides of the plant's settings)."""
    import dataclasses as dc

    from selfid_cli.config import apply_overlay, load_run_config
    from selfid_cli.core.loop import AlgorithmParams
    from selfid_cli.typedyaml import YamlDoc

    spec = exp.variants.get(variant)
    cfg = load_run_config(config, spec.base if spec else variant)
    if spec is not None:
        d = doc if doc is not None else YamlDoc(f"experiment {exp.name}", None, {})
        alg = build(AlgorithmParams, d, spec.algorithm, ("variants", variant, "algorithm"), base=cfg.algorithm)
        cfg = dc.replace(cfg, algorithm=dc.replace(alg, variant=variant))
    if condition:
        d = doc if doc is not None else YamlDoc(f"experiment {exp.name}", None, {})
        cfg = apply_overlay(cfg, d, exp.conditions[condition], ("conditions", condition))
    return cfg


def _cond(condition: str) -> str:
    return f"{condition}-" if condition else ""


def _axes(**axes: tuple) -> list[dict]:
    """Every combination of the named axes, the last one varying fastest."""
    return [dict(zip(axes, values)) for values in itertools.product(*axes.values())]


def cells(exp: Experiment) -> tuple[list[Cell], list[Cell]]:
    """(sources, cells): sources must finish before the transfer cells that use them."""
    out, sources = [], []
    g = exp.grid
    if g is not None:
        for c in _axes(condition=g.condition, variant=g.variant, object=g.object, trajectory=g.trajectory,
                       initial=g.initial, sigma=g.sigma, repeat=tuple(range(g.repeats))):
            name = (f"{_cond(c['condition'])}{c['variant']}-{_stem(c['object'])}-{_stem(c['trajectory'])}"
                    f"-n{c['initial']}-s{_fmt(c['sigma'])}-r{c['repeat']}")
            out.append(Cell("trace", name, seed=g.seed0 + c["repeat"], **c))
    tr = exp.transfer
    if tr is not None:
        for c in _axes(condition=tr.condition, variant=tr.variant, sigma=tr.sigma, repeat=tuple(range(tr.repeats))):
            src = (f"source-{_cond(c['condition'])}{c['variant']}-{_stem(tr.source_object)}-n{tr.source_initial}"
                   f"-s{_fmt(c['sigma'])}-r{c['repeat']}")
            sources.append(Cell("source", src, object=tr.source_object, trajectory=None, initial=tr.source_initial,
                                seed=tr.seed0 + c["repeat"], **c))
            for t in _axes(object=tr.objects, trajectory=tr.trajectory):
                name = (f"transfer-{_cond(c['condition'])}{c['variant']}-{_stem(tr.source_object)}-to-{_stem(t['object'])}"
                        f"-{_stem(t['trajectory'])}-s{_fmt(c['sigma'])}-r{c['repeat']}")
                out.append(Cell("transfer", name, initial=0, seed=tr.seed0 + c["repeat"], source=src, **c, **t))
    return sources, out


def _cell_folder(out: str | Path, cell: Cell) -> Path:
    return Path(out) / ("sources" if cell.kind == "source" else "cells") / cell.name


def _completed_run(folder: Path) -> dict | None:
    """The last run of a cell's session, if it completed (finished or failed for a reason)."""
    run = Session.last_run(folder)
    if run is not None and RunStatus(run.get("status", RunStatus.CRASHED)).completed:
        return run
    return None


def _skipped(cell: Cell, out: str | Path) -> dict | None:
    folder = _cell_folder(out, cell)
    run = _completed_run(folder)
    if run is None:
        return None
    return {"cell": cell.info(), "session": str(folder), "status": run["status"], "metrics": run.get("metrics", {}),
            "log": str(folder / run["log"]), "skipped": True, "seconds": 0.0}


def run_cell(cell: Cell, exp: Experiment) -> dict:
    """Run one cell in this process; never raises (a failure is a result)."""
    import dataclasses as dc

    from selfid_cli import app

    out = exp.out
    folder = _cell_folder(out, cell)
    t0 = time.perf_counter()
    base = {"cell": cell.info(), "session": str(folder)}
    done = _skipped(cell, out)
    if done is not None:
        return done
    if folder.exists():
        shutil.rmtree(folder)  # an incomplete cell (crashed run): start it again
    try:
        cfg = _variant_config(exp, cell.variant, exp.config, condition=cell.condition)
        cfg = dc.replace(cfg, algorithm=dc.replace(cfg.algorithm, mpc=dc.replace(cfg.algorithm.mpc, sigma=cell.sigma)))
        cond = cell.condition
        if cell.kind == "source":
            oc = app.explore(str(folder), cell.object, cell.initial, cfg, seed=cell.seed, condition=cond)
        elif cell.kind == "transfer":
            assert cell.source is not None and cell.trajectory is not None
            src = Path(out) / "sources" / cell.source
            oc = app.transfer(str(src), str(folder), cell.object, cell.trajectory, cfg, seed=cell.seed, condition=cond)
        else:
            assert cell.trajectory is not None
            oc = app.trace(cell.trajectory, str(folder), cell.object, cell.initial, cfg, seed=cell.seed, create=True,
                           condition=cond)
        return {**base, "status": oc.status, "metrics": oc.metrics, "log": str(oc.log),
                "skipped": False, "seconds": time.perf_counter() - t0}
    except Exception as exc:  # a broken cell must not stop the sweep
        return {**base, "status": "error", "reason": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc(limit=3), "skipped": False, "seconds": time.perf_counter() - t0}


@dataclasses.dataclass
class SweepResult:
    experiment: Experiment
    out: Path
    results: list
    seconds: float


def _run_all(todo: list[Cell], exp: Experiment, jobs: int, bar, task) -> list[dict]:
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
    if not todo:
        return results
    settings = {"n_jobs": jobs} if exp.backend is None else {"n_jobs": jobs, "backend": exp.backend}
    with parallel_config(**settings):
        par = Parallel(return_as="generator_unordered")
        for res in par(delayed(run_cell)(c, exp) for c in todo):
            results.append(res)
            if bar is not None:
                bar.advance(task)
    return results


def run_sweep(experiment: str, jobs: int | None = None, console=None, progress: bool = True) -> SweepResult:
    exp, path = load_experiment(experiment)
    out = Path(exp.out)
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
    try:
        results = _run_all(sources, exp, n_jobs, bar, task)
        results += _run_all(todo, exp, n_jobs, bar, task)
    finally:
        if ctx is not None:
            ctx.__exit__(None, None, None)
    seconds = time.perf_counter() - t0
    order = {c.name: i for i, c in enumerate(sources + todo)}
    results.sort(key=lambda r: order.get(r["cell"]["name"], 0))
    atomic_write_json(out / "sweep.json", {"experiment": dataclasses.asdict(exp), "file": str(path),
                                           "seconds": seconds, "n_jobs": n_jobs, "results": results})
    return SweepResult(exp, out, results, seconds)


def summary_lines(res: SweepResult) -> list[str]:
    from collections import Counter
    ran = [r for r in res.results if not r.get("skipped")]
    counts = Counter(r["status"] for r in res.results)
    lines = [f"{res.experiment.name}: {len(res.results)} cells ({len(ran)} run, {len(res.results) - len(ran)} already done) "
             f"in {res.seconds:.1f} s -> {res.out}"]
    lines.append("  " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    for r in res.results:
        if r["status"] == "error":
            lines.append(f"  error in {r['cell']['name']}: {r['reason']}")
    lines.append(f"  figures: selfid report {res.out} --out {res.out / 'report'}")
    return lines
