"""Experiment files: the grid of cells a sweep runs (the format is in selfid_cli/experiments/sweep.py).

``load_experiment`` reads and checks a file whole -- variants, conditions, objects,
trajectories, the run config it names -- so a mistake fails before anything runs; ``cells``
lays the grid out as the sessions to run.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Literal

from selfid_cli.config.resources import resolve
from selfid_cli.config.run import apply_paths
from selfid_cli.config.trajectory_file import MODES
from selfid_cli.config.typedyaml import build, load_yaml
from selfid_cli.core.params import ParamError, param, params
from selfid_cli.errors import ConfigError, UserError
from selfid_cli.experiments.axes import SHORTHAND, block_axes, check_conflicts, combinations, fmt, label


def _no_empty_axis(spec: Any) -> None:
    """Every axis of a grid has a value: an empty list would make no cells (and a sweep of nothing)."""
    for f in dataclasses.fields(spec):
        value = getattr(spec, f.name)
        if isinstance(value, tuple) and not value:
            raise ParamError(f.name, "an empty list makes no cells: give at least one value")
    for path, values in getattr(spec, "axes", {}).items():
        if not values:
            raise ParamError(("axes", path), "an empty list makes no cells: give at least one value")


@params
class GridSpec:
    variant: tuple[str, ...] = param(default=("default",), help="algorithm variants: default, paper or one defined under 'variants'")
    object: tuple[str, ...] = param(default=("orange_cube",), help="objects (names or paths)")
    trajectory: tuple[str, ...] = param(default=("square",), help="trajectories (names or paths)")
    initial: tuple[int, ...] = param(default=(20,), help="initial exploratory actions (2-10000, as --initial)", ge=2, le=10_000)
    sigma: tuple[float, ...] | None = param(default=None, help="shorthand for the axis algorithm.mpc.sigma "
                                            "(MPC optimization scale, action units); none: the cell's configuration's", ge=0)
    mode: tuple[str, ...] = param(default=("",), help="trace modes: path, waypoints ('': the trajectory file's)")
    axes: dict[str, list] = param(default_factory=dict, help="configuration paths to the values to sweep, e.g. "
                                  "{algorithm.learning.window: [20, 50], sim.profile: [ideal, hardware]}")
    repeats: int = param(default=1, help="repeats of each cell (seeds seed0, seed0 + 1, ...; at most 10^4)", ge=1, le=10_000)
    seed0: int = param(default=0, help="seed of the first repeat", ge=0)
    condition: tuple[str, ...] = param(default=("",), help="conditions defined under 'conditions' ('': none)")

    def __post_init__(self) -> None:
        _no_empty_axis(self)


@params
class TransferSpec:
    source_object: str = param(default="orange_cube", help="object the source models are explored on")
    source_initial: int = param(default=25, help="initial exploratory actions of the source sessions (2-10000)", ge=2, le=10_000)
    objects: tuple[str, ...] = param(default=("pill_bottle",), help="target objects")
    trajectory: tuple[str, ...] = param(default=("square",), help="trajectories traced on each target")
    variant: tuple[str, ...] = param(default=("default",), help="algorithm variants: default, paper or one defined under 'variants'")
    sigma: tuple[float, ...] | None = param(default=None, help="shorthand for the axis algorithm.mpc.sigma", ge=0)
    axes: dict[str, list] = param(default_factory=dict, help="configuration paths to the values to sweep (as grid.axes)")
    repeats: int = param(default=1, help="repeats (each with its own source session; at most 10^4)", ge=1, le=10_000)
    seed0: int = param(default=0, help="seed of the first repeat", ge=0)
    condition: tuple[str, ...] = param(default=("",), help="conditions defined under 'conditions' ('': none)")

    def __post_init__(self) -> None:
        _no_empty_axis(self)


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
    backend: str | None = param(default=None, help="where the cells run: ray or dask (a cluster), or a joblib backend (loky, multiprocessing, ...); default: the caller's, else loky")
    config: str | None = param(default=None, help="a run config file applied to every cell (see docs/configuration.md)")
    variants: dict[str, VariantSpec] = param(default_factory=dict, help="named variants (ablations) used by the grids")
    conditions: dict[str, dict] = param(default_factory=dict, help="named overrides of the plant's (or the algorithm's) "
                                        "settings, as in a config file, e.g. {no-friction: {sim: {effects: ...}}}")
    grid: GridSpec | tuple[GridSpec, ...] | None = param(default=None, help="ordinary cells: a grid, or a list of "
                                                         "grids (their cells together, each grid's product apart)")
    transfer: TransferSpec | None = param(default=None, help="transfer cells")

    def __post_init__(self):
        if self.grid is None and self.transfer is None:
            raise ParamError("grid", "give a grid, a transfer block, or both")
        if self.n_jobs == 0:
            raise ParamError("n_jobs", "must not be 0")


@dataclasses.dataclass(frozen=True)
class Cell:
    """One session to run. kind: 'trace' (explore then trace), 'source' (explore only) or 'transfer'.

    axes: ((configuration path, value), ...) the cell sets over its variant and condition
    (experiments/axes.py); mode: the trace mode ('': the trajectory file's)."""

    kind: str
    name: str
    variant: str
    object: str
    trajectory: str | None
    initial: int
    repeat: int
    seed: int
    source: str | None = None
    condition: str = ""
    mode: str = ""
    axes: tuple = ()

    def info(self) -> dict:
        d = dataclasses.asdict(self)
        d["axes"] = dict(self.axes)
        return d


def blocks(exp: Experiment) -> list[tuple[tuple, GridSpec | TransferSpec]]:
    """The experiment's grids and transfer block, each with its place in the file
    (("grid",), ("grid", 1), ("transfer",))."""
    grids: tuple = () if exp.grid is None else (exp.grid,) if isinstance(exp.grid, GridSpec) else exp.grid
    out: list[tuple[tuple, GridSpec | TransferSpec]] = \
        [(("grid",) if isinstance(exp.grid, GridSpec) else ("grid", i), g) for i, g in enumerate(grids)]
    return out + ([(("transfer",), exp.transfer)] if exp.transfer is not None else [])


def _stem(name: str) -> str:
    return Path(name).stem


def load_experiment(name_or_path: str) -> tuple[Experiment, Path]:
    path = resolve("experiments", name_or_path)
    doc = load_yaml(path)
    exp = build(Experiment, doc)
    from selfid_cli.config.run import VARIANTS
    for name in exp.variants:
        if name in VARIANTS:
            raise doc.error(("variants", name), f"{name!r} is a preset already; choose another name")
        variant_config(exp, name, None, doc)  # validates the overrides now
    for key, block in blocks(exp):
        for v in block.variant:
            if v not in VARIANTS and v not in exp.variants:
                raise doc.error((*key, "variant"), f"unknown variant {v!r} (presets: {', '.join(VARIANTS)}; "
                                                  f"defined here: {', '.join(exp.variants) or 'none'})")
        for c in block.condition:
            if c and c not in exp.conditions:
                raise doc.error((*key, "condition"), f"unknown condition {c!r} (defined here: "
                                                    f"{', '.join(exp.conditions) or 'none'})")
    for c in exp.conditions:
        variant_config(exp, "default", exp.config, doc, c)  # validates the overrides now
    for key, block in blocks(exp):
        axes = block_axes(block, doc, key)
        check_conflicts(exp, doc, key, block.variant, block.condition, axes)
        base = variant_config(exp, "default", exp.config, doc)
        for ax, values in axes.items():  # every value of every axis applies
            for v in values:
                try:
                    apply_paths(base, {ax: v}, "")
                except UserError as exc:
                    problem = exc.problem if isinstance(exc, ConfigError) else str(exc)
                    raise doc.error((*key, "axes", ax), f"{v!r}: {problem}") from None
        for m in getattr(block, "mode", ()):
            if m not in ("", *MODES):
                raise doc.error((*key, "mode"), f"unknown mode {m!r} (path, waypoints, or '' for the file's)")
    sources, todo = cells(exp)
    seen: set[str] = set()
    for cell in sources + todo:
        if cell.name in seen:
            raise doc.error(("grid",), f"two cells are both named {cell.name!r}: the grids overlap (a cell may be "
                                       "listed once)")
        seen.add(cell.name)
    # check every object and trajectory now, so a typo fails before anything runs
    from selfid_cli.config.trajectory_file import load_trajectory
    from selfid_cli.plants import registry
    from selfid_cli.runs.plan import check_trajectory
    cfg = variant_config(exp, "default", exp.config, doc)
    backend = registry.get(cfg.backend)
    for key, block in blocks(exp):
        objs = block.object if isinstance(block, GridSpec) else (block.source_object, *block.objects)
        refs = []
        for o in objs:
            try:
                refs.append(backend.check_object(cfg.plant, o))
            except UserError as exc:
                raise doc.error((*key, "object" if isinstance(block, GridSpec) else "objects"), str(exc)) from None
        for t in block.trajectory:
            try:
                traj = load_trajectory(t)
                for ref in refs:  # every cell's trajectory on every cell's object
                    check_trajectory(traj, cfg, ref, force=False)
            except UserError as exc:
                raise doc.error((*key, "trajectory"), str(exc)) from None
    return exp, path


def variant_config(exp: Experiment, variant: str, config: str | None, doc=None, condition: str = "",
                   axes: tuple = ()):
    """The RunConfig of a cell: its variant (a preset, or a named variant's preset + overrides)
    under its condition (overrides of the plant's settings), then its axis values (the order of
    experiments/axes.py)."""
    import dataclasses as dc

    from selfid_cli.config.run import apply_overlay, load_run_config
    from selfid_cli.config.typedyaml import YamlDoc
    from selfid_cli.core.loop import AlgorithmParams

    spec = exp.variants.get(variant)
    try:
        cfg = load_run_config(config, spec.base if spec else variant)
    except UserError as exc:  # the run config the experiment names: say where it is named
        if doc is None or config is None:
            raise
        raise doc.error(("config",), str(exc)) from None
    if spec is not None:
        d = doc if doc is not None else YamlDoc(f"experiment {exp.name}", None, {})
        alg = build(AlgorithmParams, d, spec.algorithm, ("variants", variant, "algorithm"), base=cfg.algorithm)
        cfg = dc.replace(cfg, algorithm=dc.replace(alg, variant=variant))
    if condition:
        d = doc if doc is not None else YamlDoc(f"experiment {exp.name}", None, {})
        cfg = apply_overlay(cfg, d, exp.conditions[condition], ("conditions", condition))
    return apply_paths(cfg, dict(axes), f"experiment {exp.name}: axes")


def _cond(condition: str) -> str:
    return f"{condition}-" if condition else ""


def _axes(**axes: tuple) -> list[dict]:
    """Every combination of the named axes, the last one varying fastest."""
    return [dict(zip(axes, values)) for values in itertools.product(*axes.values())]


class _Names:
    """Cell names: ``{condition-}{variant}-{object}-{trajectory}-n{initial}-s{sigma}{-axis...}{-mode}-r{repeat}``
    with the sigma the cell runs at (its configuration's, whatever sets it) and every other axis
    by its short label (experiments/axes.py)."""

    def __init__(self, exp: Experiment, paths: list[str]) -> None:
        self.exp, self.paths = exp, paths
        self.sigmas: dict[tuple, float] = {}

    def sigma(self, variant: str, condition: str, axes: tuple) -> str:
        key = (variant, condition, axes)
        if key not in self.sigmas:
            self.sigmas[key] = variant_config(self.exp, variant, self.exp.config, condition=condition,
                                              axes=axes).algorithm.mpc.sigma
        return f"s{fmt(float(self.sigmas[key]))}"

    def axes(self, axes: tuple, mode: str = "") -> str:
        extra = "".join(f"-{label(p, self.paths)}{fmt(v)}" for p, v in axes if p != SHORTHAND["sigma"])
        return extra + (f"-{mode}" if mode else "")


def cells(exp: Experiment) -> tuple[list[Cell], list[Cell]]:
    """(sources, cells): sources must finish before the transfer cells that use them."""
    out, sources = [], []
    for _, g in blocks(exp):
        if not isinstance(g, GridSpec):
            continue
        axes = block_axes(g, None, ())
        names = _Names(exp, list(axes))
        for c in _axes(condition=g.condition, variant=g.variant, object=g.object, trajectory=g.trajectory,
                       initial=g.initial, axes=tuple(combinations(axes)), mode=g.mode, repeat=tuple(range(g.repeats))):
            name = (f"{_cond(c['condition'])}{c['variant']}-{_stem(c['object'])}-{_stem(c['trajectory'])}"
                    f"-n{c['initial']}-{names.sigma(c['variant'], c['condition'], c['axes'])}"
                    f"{names.axes(c['axes'], c['mode'])}-r{c['repeat']}")
            out.append(Cell("trace", name, seed=g.seed0 + c["repeat"], **c))
    tr = exp.transfer
    if tr is not None:
        axes = block_axes(tr, None, ())
        names = _Names(exp, list(axes))
        for c in _axes(condition=tr.condition, variant=tr.variant, axes=tuple(combinations(axes)),
                       repeat=tuple(range(tr.repeats))):
            tag = f"{names.sigma(c['variant'], c['condition'], c['axes'])}{names.axes(c['axes'])}-r{c['repeat']}"
            src = f"source-{_cond(c['condition'])}{c['variant']}-{_stem(tr.source_object)}-n{tr.source_initial}-{tag}"
            sources.append(Cell("source", src, object=tr.source_object, trajectory=None, initial=tr.source_initial,
                                seed=tr.seed0 + c["repeat"], **c))
            for t in _axes(object=tr.objects, trajectory=tr.trajectory):
                name = (f"transfer-{_cond(c['condition'])}{c['variant']}-{_stem(tr.source_object)}-to-{_stem(t['object'])}"
                        f"-{_stem(t['trajectory'])}-{tag}")
                out.append(Cell("transfer", name, initial=0, seed=tr.seed0 + c["repeat"], source=src, **c, **t))
    return sources, out


# How long a cell takes, estimated so that a sweep starts its longest cells first (its last cells
# are then short ones, and no worker idles at the end while another finishes a long one). A
# least-squares fit to the seconds of exp1's 500 default-variant cells on this 2-core machine
# (sweep.json): 0.06 s a cell, 2.5 ms an initial exploratory action, 25 ms a mm of trajectory
# (the MPC steps); a cell of the paper variant, or of a named variant based on it, took about 10
# times as long on average (exp1: 8.0 s against 0.73 s; the variants sweep: 7.5 s against
# 0.66 s), most of it adapting actions and their refits. Only the order depends on these.
CELL_S, ACTION_S, MM_S = 0.06, 0.0025, 0.025
PAPER_FACTOR = 10.0


def estimated_seconds(cell: Cell, path_mm: float, paper: bool) -> float:
    """A cell's estimated duration, s: ``path_mm`` the length of its trajectory (0: none),
    ``paper`` whether its variant is the paper's."""
    return (CELL_S + ACTION_S * cell.initial + MM_S * path_mm) * (PAPER_FACTOR if paper else 1.0)


def longest_first(todo: Sequence[Cell], seconds: Callable[[Cell], float]) -> list[Cell]:
    """The cells, the longest by ``seconds`` first; cells estimated alike keep their order."""
    return sorted(todo, key=seconds, reverse=True)  # sorted is stable, also in reverse


def cell_estimates(exp: Experiment) -> Callable[[Cell], float]:
    """``estimated_seconds`` of this experiment's cells (each trajectory read once)."""
    from selfid_cli.config.trajectory_file import load_trajectory
    lengths: dict[str, float] = {}

    def seconds(cell: Cell) -> float:
        mm = 0.0
        if cell.trajectory is not None:
            if cell.trajectory not in lengths:
                lengths[cell.trajectory] = load_trajectory(cell.trajectory).length()
            mm = lengths[cell.trajectory]
        spec = exp.variants.get(cell.variant)
        return estimated_seconds(cell, mm, (spec.base if spec is not None else cell.variant) == "paper")
    return seconds


def cell_folder(out: str | Path, cell: Cell) -> Path:
    return Path(out) / ("sources" if cell.kind == "source" else "cells") / cell.name
