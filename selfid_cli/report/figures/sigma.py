"""Fig. 10: adapting actions against the MPC optimization scale sigma, per variant, beside the
paper's hardware numbers, and the error and share of finished traces at each sigma; sigma.png."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from selfid_cli.report.runs import Run
from selfid_cli.report.style import level_panels, save

PAPER_ADAPT = {0.02: 12.0, 0.03: 3.0, 0.05: 1.5, 0.1: 3.75, 0.2: 3.0, 0.3: 0.75}  # mean adapting actions


@dataclasses.dataclass
class SigmaSeries:
    """One variant, one entry per sigma."""

    adapt_mean: list[float]       # the bar heights (nan where no trace)
    adapt_sem: list[float]        # their error bars, the standard error of the mean (0 below two traces)
    error_mean: list[float]       # mean error of the finished traces (nan where none finished)
    share_finished: list[float]


@dataclasses.dataclass
class SigmaFigure:
    paths: list[Path]
    levels: list[float]
    series: dict[str, SigmaSeries]


def _series(cells: list[list[Run]]) -> SigmaSeries:
    adapt = [[r.adapt_actions for r in c] for c in cells]
    errs = [[e for e in (r.error_mean() for r in c if r.finished) if e is not None] for c in cells]
    return SigmaSeries(adapt_mean=[float(np.mean(a)) if a else np.nan for a in adapt],
                       adapt_sem=[float(np.std(a, ddof=1) / np.sqrt(len(a))) if len(a) > 1 else 0.0 for a in adapt],
                       error_mean=[float(np.mean(e)) if e else np.nan for e in errs],
                       share_finished=[sum(r.finished for r in c) / max(1, len(c)) for c in cells])


def fig_sigma(runs: list[Run], out: Path) -> SigmaFigure:
    panels = level_panels(runs, lambda r: r.sigma)
    if panels is None:
        return SigmaFigure([], [], {})
    levels, variants, colors = panels.levels, panels.variants, panels.colors
    series = {v: _series([panels.cell(v, s) for s in levels]) for v in variants}
    a1, a2 = panels.axes
    x = np.arange(len(levels))
    width = 0.8 / len(variants)
    for i, v in enumerate(variants):
        s = series[v]
        pos = x - 0.4 + width * (i + 0.5)
        a1.bar(pos, s.adapt_mean, width=width * 0.9, color=colors[v], alpha=0.8, label=f"{v} (sim)")
        a1.errorbar(pos, s.adapt_mean, yerr=s.adapt_sem, fmt="none", ecolor="black", capsize=2, lw=0.8)
        a2.plot(x, s.error_mean, "o-", color=colors[v], ms=3, label=f"{v}: mean error")
        a2.plot(x, s.share_finished, "^:", color=colors[v], ms=3, label=f"{v}: share finished")
    a1.plot(x, [PAPER_ADAPT.get(s, np.nan) for s in levels], "s:", color="black", ms=3, label="paper (hardware)")
    for ax in (a1, a2):
        ax.set_xticks(x, [f"{s:g}" for s in levels])
        ax.set_xlabel("MPC optimization scale (σ)")
        ax.legend(frameon=False, loc="best")
    a1.set_ylabel("# of adapting actions (mean ± s.e.)")
    a2.set_ylabel("mm  /  share")
    a1.set_title("Adapting actions")
    a2.set_title("Error and completion")
    return SigmaFigure(save(panels.fig, out, "sigma"), levels, series)
