"""Fig. 10: adapting actions against the MPC optimization scale sigma, per variant, beside the
paper's hardware numbers, then the error and the share of finished traces at each sigma, each
on its own axes; sigma.png.

The bars are over the finished traces (n above each; a bar of height 0 is drawn as a mark on the
axis, so that it shows); the traces that did not finish are drawn apart, as x marks at their
mean. The error panel shows each finished trace's mean error as a point, their mean and
standard deviation, and n, on an axis from 0 (a spread of thousandths of a mm looks like one).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from selfid_cli.report.runs import Run
from selfid_cli.report.style import count_labels, level_panels, points, save

PAPER_ADAPT = {0.02: 12.0, 0.03: 3.0, 0.05: 1.5, 0.1: 3.75, 0.2: 3.0, 0.3: 0.75}  # mean adapting actions


@dataclasses.dataclass
class SigmaSeries:
    """One variant, one entry per sigma."""

    adapt_mean: list[float]       # the bar heights: mean adapting actions of the finished traces (nan: none)
    adapt_sem: list[float]        # their error bars, the standard error of the mean (0 below two traces)
    finished: list[int]           # the n of each bar
    adapt_mean_unfinished: list[float]   # the x marks: mean adapting actions of the other traces (nan: none)
    error_mean: list[float]       # mean error of the finished traces (nan where none finished)
    errors: list[list[float]]     # each finished trace's mean error (the error panel's points and n)
    error_sd: list[float]         # their standard deviation (0 below two traces)
    share_finished: list[float]
    runs: list[int]


@dataclasses.dataclass
class SigmaFigure:
    paths: list[Path]
    levels: list[float]
    series: dict[str, SigmaSeries]


def _mean(v: list) -> float:
    return float(np.mean(v)) if v else np.nan


def _series(cells: list[list[Run]]) -> SigmaSeries:
    done = [[r.adapt_actions for r in c if r.finished] for c in cells]
    errs = [[e for r in c if r.finished and (e := r.error_mean()) is not None] for c in cells]
    return SigmaSeries(adapt_mean=[_mean(a) for a in done],
                       adapt_sem=[float(np.std(a, ddof=1) / np.sqrt(len(a))) if len(a) > 1 else 0.0 for a in done],
                       finished=[len(a) for a in done],
                       adapt_mean_unfinished=[_mean([r.adapt_actions for r in c if not r.finished]) for c in cells],
                       error_mean=[_mean(e) for e in errs], errors=errs,
                       error_sd=[float(np.std(e, ddof=1)) if len(e) > 1 else 0.0 for e in errs],
                       share_finished=[sum(r.finished for r in c) / max(1, len(c)) for c in cells],
                       runs=[len(c) for c in cells])


def fig_sigma(runs: list[Run], out: Path) -> SigmaFigure:
    panels = level_panels(runs, lambda r: r.sigma, panels=3)
    if panels is None:
        return SigmaFigure([], [], {})
    levels, variants, colors = panels.levels, panels.variants, panels.colors
    series = {v: _series([panels.cell(v, s) for s in levels]) for v in variants}
    a1, a2, a3 = panels.axes
    x = np.arange(len(levels))
    width = 0.8 / len(variants)
    for i, v in enumerate(variants):
        s = series[v]
        pos = x - 0.4 + width * (i + 0.5)
        a1.bar(pos, s.adapt_mean, width=width * 0.9, color=colors[v], alpha=0.8, label=f"{v} (sim), finished")
        a1.plot(pos, s.adapt_mean, "_", color=colors[v], ms=10, mew=2)  # a bar of height 0 still shows
        a1.errorbar(pos, s.adapt_mean, yerr=s.adapt_sem, fmt="none", ecolor="black", capsize=2, lw=0.8)
        if not np.all(np.isnan(s.adapt_mean_unfinished)):
            a1.plot(pos, s.adapt_mean_unfinished, "x", color=colors[v], ms=4, label=f"{v}: not finished (mean)")
        count_labels(a1, pos, s.finished, color=colors[v], row=i)
        points(a2, s.errors, pos, colors[v], width=width)
        a2.errorbar(pos, s.error_mean, yerr=s.error_sd, fmt="_-", color=colors[v], ms=8, mew=1.5, capsize=2, lw=0.8,
                    label=f"{v}: mean ± s.d.")
        count_labels(a2, pos, [len(e) for e in s.errors], color=colors[v], row=i)
        a3.plot(x, 100 * np.asarray(s.share_finished), "^:", color=colors[v], ms=3, label=v)
        count_labels(a3, x, [f"{f}/{n}" for f, n in zip(s.finished, s.runs)], color=colors[v], prefix="", row=i)
    a1.plot(x, [PAPER_ADAPT.get(s, np.nan) for s in levels], "s:", color="black", ms=3, label="paper (hardware)")
    for ax in (a1, a2, a3):
        ax.set_xticks(x, [f"{s:g}" for s in levels])
        ax.set_xlabel("MPC optimization scale (σ)")
        ax.legend(frameon=False, loc="best")
    a1.set_ylabel("# of adapting actions (mean ± s.e.)")
    a2.set_ylabel("mean error of a trace, Eq. 7 (mm)")
    a2.set_ylim(bottom=0)
    a3.set_ylabel("traces finished (%)")
    a3.set_ylim(0, 105)
    a1.set_title("Adapting actions (finished traces)", pad=10 + 8 * (len(variants) - 1))
    a2.set_title("Error (finished traces: each, mean ± s.d.)", pad=10 + 8 * (len(variants) - 1))
    a3.set_title("Completion (finished / all)", pad=10 + 8 * (len(variants) - 1))
    return SigmaFigure(save(panels.fig, out, "sigma"), levels, series)
