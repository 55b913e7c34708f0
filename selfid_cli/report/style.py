"""How the figures look, in the style of the paper: matplotlib settings, colours, the paper's order
of objects, box plots, saving (PNG and PDF), and the two-panel figure of runs against a level
(Figs. 9 and 10)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from selfid_cli.report.runs import Run

BLUE = (0.28235, 0.52157, 0.92941)     # the paper's mycolor1
GREEN = (0.23529, 0.72941, 0.32941)    # mycolor2
VARIANT_PALETTE = [BLUE, (0.85, 0.45, 0.1), (0.5, 0.5, 0.5), (0.6, 0.2, 0.7)]
OBJECT_ORDER = ["pill_bottle", "mustard_bottle", "apple", "orange_cube", "toy_airplane"]  # objects #1-#5


def pyplot():
    """matplotlib.pyplot, headless, with the paper's fonts and grid."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"font.size": 8, "axes.titlesize": 8, "axes.labelsize": 8, "legend.fontsize": 7,
                         "xtick.labelsize": 7, "ytick.labelsize": 7, "axes.grid": True, "grid.color": "0.9",
                         "axes.spines.top": False, "axes.spines.right": False})
    return plt


def save(fig, out: Path, name: str, tight: bool = True) -> list[Path]:
    """Lay out, write PNG and PDF, close the figure. ``name`` may hold a run label's settings
    (``default [sim.profile=hardware]``): the file name keeps letters, digits and ``._-=+@``."""
    import re

    import matplotlib.pyplot as plt
    if tight:
        fig.tight_layout()
    name = re.sub(r"_+", "_", re.sub(r"[^\w.=+@-]", "_", name)).strip("_")
    paths = [out / f"{name}.png", out / f"{name}.pdf"]
    fig.savefig(paths[0], dpi=150, bbox_inches="tight")
    fig.savefig(paths[1], bbox_inches="tight")
    plt.close(fig)
    return paths


def object_key(name: str) -> tuple:
    """Sort key: the paper's objects in its order, then any other by name."""
    return (OBJECT_ORDER.index(name), name) if name in OBJECT_ORDER else (len(OBJECT_ORDER), name)


def variant_colors(variants: list[str]) -> dict[str, tuple]:
    return {v: VARIANT_PALETTE[i % len(VARIANT_PALETTE)] for i, v in enumerate(variants)}


def count_labels(ax, positions, counts, color="0.3", prefix="n=", row: int = 0) -> None:
    """'n=k' above each position, at the top of the axes (how many traces a box or bar holds);
    ``row`` stacks a second variant's labels above the first's where they would overlap."""
    import matplotlib.transforms as mtransforms
    trans = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
    for x, n in zip(positions, counts):
        ax.text(x, 1.0 + 0.045 * row, f"{prefix}{n}", transform=trans, ha="center", va="bottom", fontsize=5.5,
                color=color, clip_on=False)


MIN_BOX = 5  # fewer values than this are drawn as points: a box of 2 or 4 says less than they do


def points(ax, groups: Sequence[Sequence[float]], positions, color, width=0.35, label=None) -> None:
    """Each value of each group as a hollow circle, spread evenly across the group's width."""
    xs, ys = [], []
    for x, g in zip(positions, groups):
        k = len(g)
        xs += list(x + (np.linspace(-0.25, 0.25, k) * width if k > 1 else [0.0]))
        ys += list(g)
    if xs:
        ax.plot(xs, ys, "o", mfc="none", color=color, ms=3.5, mew=0.8, linestyle="none", label=label)


def boxes(ax, groups: Sequence[Sequence[float]], positions, color, width=0.35, label=None, counts: bool = True,
          row: int = 0) -> None:
    """One box per group at its position, with its n above (``row``: see count_labels); a group
    of fewer than MIN_BOX values is drawn as its points instead; an empty group keeps its
    place, drawn as nothing but its n=0."""
    if counts:
        count_labels(ax, positions, [len(g) for g in groups], color=color, row=row)
    few = [(x, g) for x, g in zip(positions, groups) if 0 < len(g) < MIN_BOX]
    many = [(x, g) for x, g in zip(positions, groups) if len(g) >= MIN_BOX]
    if few:
        points(ax, [g for _, g in few], [x for x, _ in few], color, width, label=label if not many else None)
    if not many:
        return
    bp = ax.boxplot([g for _, g in many], positions=[x for x, _ in many], widths=width, patch_artist=False,
                    showfliers=True, boxprops={"color": color}, whiskerprops={"color": color, "ls": "--"},
                    capprops={"color": color}, medianprops={"color": color},
                    flierprops={"marker": "+", "markeredgecolor": "red", "ms": 4})
    if label:
        bp["boxes"][0].set_label(label)


@dataclasses.dataclass
class LevelPanels:
    """Traces grouped by variant and by the level of one setting, and the 1x2 figure to draw them on."""

    runs: list[Run]
    level: Callable[[Run], Any]
    levels: list
    variants: list[str]
    colors: dict[str, tuple]
    fig: Any
    axes: tuple

    def cell(self, variant: str, level) -> list[Run]:
        """The runs of one variant at one level, in log order."""
        return [r for r in self.runs if r.variant == variant and self.level(r) == level]


def level_panels(runs: list[Run], level: Callable[[Run], Any], panels: int = 2) -> LevelPanels | None:
    """The traces that have a level (``level(run)`` not None), on a new 1 x ``panels`` figure;
    None when they span fewer than two levels, as there is nothing to compare."""
    rs = [r for r in runs if r.command == "trace" and r.keypoints is not None and level(r) is not None]
    levels = sorted({level(r) for r in rs})
    if len(levels) < 2:
        return None
    variants = sorted({r.variant for r in rs})
    plt = pyplot()
    fig, axes = plt.subplots(1, panels, figsize=(3.5 * panels, 3.0))
    return LevelPanels(rs, level, levels, variants, variant_colors(variants), fig, tuple(axes))


def unfinished_marks(ax, groups: Sequence[Sequence[float]], positions, color, label=None) -> None:
    """The values of the traces that did not finish, as x marks beside the boxes of those that did."""
    xs = [x for x, g in zip(positions, groups) for _ in g]
    ys = [v for g in groups for v in g]
    if xs:
        ax.plot(xs, ys, "x", color=color, ms=3.5, mew=0.8, alpha=0.8, label=label, linestyle="none")
