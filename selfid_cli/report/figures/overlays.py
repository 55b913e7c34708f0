"""Figs. 1, 4 and 8: each trace drawn over its reference, one grid per variant and kind (trace,
transfer), objects by row and trajectories by column; overlays_<variant>[_transfer].png."""

from __future__ import annotations

import dataclasses
from collections import defaultdict
from pathlib import Path

import numpy as np

from selfid_cli.core.records import Phase
from selfid_cli.report.runs import Run
from selfid_cli.report.style import BLUE, GREEN, object_key, pyplot, save

TRAJECTORY_ORDER = ["triangle", "square", "pi", "spiral"]


@dataclasses.dataclass
class Overlay:
    """What one panel shows of a run, POM in mm."""

    run: Run
    reference: np.ndarray | None    # start, then the keypoints
    executed: np.ndarray | None     # the path from the first MPC or adapting action on
    exploratory: np.ndarray         # where exploratory actions led, (k, 2)
    adapting: np.ndarray            # where adapting actions led, (k, 2)


@dataclasses.dataclass
class OverlayGrid:
    name: str                                 # file name without extension
    variant: str
    kind: str                                 # "trace" or "transfer"
    cells: dict[tuple[str, str], Overlay]     # (object, trajectory) -> its panel
    counts: dict[tuple[str, str], int] = dataclasses.field(default_factory=dict)  # traces behind each panel
    initials: dict[tuple[str, str], set] = dataclasses.field(default_factory=dict)  # their initial actions

    def title(self) -> str:
        """What the grid draws: one trace per panel, which one, and of how many."""
        what = "Model transfer" if self.kind == "transfer" else "Trajectory tracing"
        n = sorted(set(self.counts.values())) or [1]
        of = f"{n[0]}" if len(n) == 1 else f"{n[0]}-{n[-1]}"
        which = "the lowest seed"
        if any(len(v) > 1 for v in self.initials.values()):
            which += " (its traces differ in initial actions:\neach panel names its seed and initial actions)"
        return f"{what} - variant {self.variant} (POM, mm)\none trace per panel of n = {of}, {which}"


@dataclasses.dataclass
class OverlaysFigure:
    paths: list[Path]
    grids: list[OverlayGrid]


def overlay(r: Run) -> Overlay:
    ref = np.vstack([r.start[None], r.keypoints]) if r.keypoints is not None and r.start is not None else None
    steered = [i for i, p in enumerate(r.phases) if p in (Phase.MPC, Phase.ADAPT)]
    # the POM after action i is z[i + 1]
    ex = [i + 1 for i, p in enumerate(r.phases) if p == Phase.EXPLORE]
    ad = [i + 1 for i, p in enumerate(r.phases) if p == Phase.ADAPT]
    return Overlay(r, ref, r.z[steered[0]:] if steered else None, r.z[ex], r.z[ad])


def draw_overlay(ax, o: Overlay) -> None:
    """Reference green, path blue, keypoints red, exploratory (black x) and adapting (magenta
    triangles) actions where they happened."""
    r = o.run
    if o.reference is not None:
        assert r.keypoints is not None  # overlay() makes a reference only from keypoints
        ax.plot(o.reference[:, 0], o.reference[:, 1], "-", color=GREEN, lw=2.0, alpha=0.8, label="reference", zorder=1)
        ax.plot(r.keypoints[:, 0], r.keypoints[:, 1], "o", color="red", ms=3, label="keypoints", zorder=4)
    if o.executed is not None:
        ax.plot(o.executed[:, 0], o.executed[:, 1], "-", color=BLUE, lw=0.9, label="executed", zorder=2)
    if len(o.exploratory):
        ax.plot(o.exploratory[:, 0], o.exploratory[:, 1], "x", color="black", ms=3, mew=0.7, label="exploratory", zorder=3)
    if len(o.adapting):
        ax.plot(o.adapting[:, 0], o.adapting[:, 1], "^", color="magenta", ms=3.5, label="adapting", zorder=5)
    ax.set_aspect("equal", adjustable="datalim")
    e = r.error_mean()
    what = f"error {e:.2f} mm, {r.adapt_actions} adapting" if e is not None else f"{r.adapt_actions} adapting"
    if not r.finished:  # on its own line, so it stays within the panel
        what = f"{r.status.replace('_', ' ')}{'' if r.complete else ', log cut short'}: {r.reached}/{r.total}\n{what}"
    initial = f"the source's {r.model_initial} initial" if r.command == "transfer" else f"{r.model_initial} initial"
    ax.set_title(f"{r.object} / {r.trajectory} (seed {r.seed}, {initial})\n{what}", fontsize=6,
                 color="black" if r.finished else "crimson")
    ax.tick_params(labelsize=6)


def _trajectory_key(t: str | None) -> int:
    return TRAJECTORY_ORDER.index(t) if t in TRAJECTORY_ORDER else 9


def _grids(runs: list[Run]) -> list[OverlayGrid]:
    by_variant: dict[str, dict] = defaultdict(dict)
    counts: dict[str, dict] = defaultdict(lambda: defaultdict(int))
    initials: dict[str, dict] = defaultdict(lambda: defaultdict(set))
    traced = [r for r in runs if r.keypoints is not None]
    for r in sorted(traced, key=lambda r: (r.seed, r.model_initial != 20, r.model_initial, str(r.path))):
        key = (r.object, r.trajectory, "transfer" if r.command == "transfer" else "trace")
        by_variant[r.variant].setdefault(key, r)   # one run per cell: the lowest seed, 20 actions first
        counts[r.variant][key] += 1
        initials[r.variant][key].add(r.model_initial)
    grids = []
    for variant, cells in sorted(by_variant.items()):
        for kind in ("trace", "transfer"):
            sel = {(k[0], k[1]): overlay(r) for k, r in cells.items() if k[2] == kind}
            if sel:
                n = {(k[0], k[1]): c for k, c in counts[variant].items() if k[2] == kind}
                init = {(k[0], k[1]): v for k, v in initials[variant].items() if k[2] == kind}
                grids.append(OverlayGrid(f"overlays_{variant}" + ("_transfer" if kind == "transfer" else ""),
                                         variant, kind, sel, n, init))
    return grids


def _draw_grid(plt, grid: OverlayGrid, trajs: list, out: Path) -> list[Path]:
    objs = sorted({o for o, _ in grid.cells}, key=object_key)
    fig, axes = plt.subplots(len(objs), len(trajs), figsize=(2.1 * len(trajs), 2.1 * len(objs)), squeeze=False)
    for i, o in enumerate(objs):
        for j, t in enumerate(trajs):
            ax = axes[i][j]
            cell = grid.cells.get((o, t))
            if cell is None:
                ax.axis("off")
                continue
            draw_overlay(ax, cell)
    h, lab = [], []
    for ax in axes.ravel():
        for hh, ll in zip(*ax.get_legend_handles_labels()):
            if ll not in lab:
                h.append(hh)
                lab.append(ll)
    fig.legend(h, lab, loc="lower center", ncol=len(lab), frameon=False, bbox_to_anchor=(0.5, -0.01))
    fig.suptitle(grid.title(), y=1.0, fontsize=7)
    fig.tight_layout(rect=(0, 0.03, 1, 0.98 - 0.04 * grid.title().count("\n") / len(objs)))
    return save(fig, out, grid.name, tight=False)


def fig_overlays(runs: list[Run], out: Path) -> OverlaysFigure:
    plt = pyplot()
    grids = _grids(runs)
    paths = []
    for variant in dict.fromkeys(g.variant for g in grids):
        # one set of columns per variant, its trace and transfer grids alike
        trajs = sorted({t for g in grids if g.variant == variant for _, t in g.cells}, key=_trajectory_key)
        for grid in (g for g in grids if g.variant == variant):
            paths += _draw_grid(plt, grid, trajs, out)
    return OverlaysFigure(paths, grids)
