"""Fig. 9: manipulation error and adapting actions against the number of initial exploratory
actions behind each trace's model, per variant, beside the paper's hardware numbers;
initial_actions.png.

Boxes hold the finished traces (their n above each); the adapting actions of the traces that
did not finish are drawn beside them as x marks, never pooled into the boxes.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from selfid_cli.report.runs import Run
from selfid_cli.report.style import boxes, level_panels, save, unfinished_marks
from selfid_cli.report.tables import level

PAPER_ERROR = {10: 0.82, 15: 0.73, 20: 0.52, 25: 0.55, 30: 0.53}   # mean error, mm
PAPER_ADAPT = {10: 15, 15: 9, 20: 0, 25: 0, 30: 0}                # median adapting actions


@dataclasses.dataclass
class InitialSeries:
    """One variant, one entry per level of initial actions."""

    errors: list[list[float]]    # the error boxes: mean error (Eq. 7) of each finished trace
    error_means: list[float]     # the dashed line over them (nan where none finished)
    adapt: list[list[int]]       # the adapting boxes: adapting actions of each finished trace
    adapt_unfinished: list[list[int]]   # the x marks: those of the traces that did not finish


@dataclasses.dataclass
class InitialActionsFigure:
    paths: list[Path]
    levels: list[int]
    series: dict[str, InitialSeries]


def fig_initial(runs: list[Run], out: Path) -> InitialActionsFigure:
    panels = level_panels(runs, level)
    if panels is None:
        return InitialActionsFigure([], [], {})
    levels, variants, colors = panels.levels, panels.variants, panels.colors
    series = {}
    for v in variants:
        cells = [panels.cell(v, n) for n in levels]
        errs = [[e for e in (r.error_mean() for r in c if r.finished) if e is not None] for c in cells]
        series[v] = InitialSeries(errs, [float(np.mean(e)) if e else np.nan for e in errs],
                                  [[r.adapt_actions for r in c if r.finished] for c in cells],
                                  [[r.adapt_actions for r in c if not r.finished] for c in cells])
    a1, a2 = panels.axes
    off = np.linspace(-0.2, 0.2, len(variants)) if len(variants) > 1 else [0.0]
    x = np.arange(len(levels))
    width = 0.3 / len(variants) * 2
    for i, (v, dx) in enumerate(zip(variants, off)):
        s = series[v]
        boxes(a1, s.errors, x + dx, colors[v], width=width, label=f"{v} (sim), finished", row=i)
        a1.plot(x + dx, s.error_means, "o--", color=colors[v], ms=3)
        boxes(a2, s.adapt, x + dx, colors[v], width=width, label=f"{v} (sim), finished", row=i)
        unfinished_marks(a2, s.adapt_unfinished, x + dx + width * 0.6, colors[v],
                         label=f"{v}: not finished" if any(s.adapt_unfinished) else None)
    a1.plot(x, [PAPER_ERROR.get(n, np.nan) for n in levels], "s:", color="black", ms=3, label="paper (hardware), mean")
    a2.plot(x, [PAPER_ADAPT.get(n, np.nan) for n in levels], "s:", color="black", ms=3,
            label="paper (hardware), median")
    for ax, yl in ((a1, "Manipulation error (mm)"), (a2, "# of adapting actions")):
        ax.set_xticks(x, [str(n) for n in levels])
        ax.set_xlabel("# of initial actions")
        ax.set_ylabel(yl)
        ax.legend(loc="best", frameon=False)
    pad = 10 + 8 * (len(variants) - 1)  # above the stacked count labels
    a1.set_title("Error, Eq. 7 (finished traces)", pad=pad)
    a2.set_title("Adapting actions (boxes: finished)", pad=pad)
    return InitialActionsFigure(save(panels.fig, out, "initial_actions"), levels, series)
