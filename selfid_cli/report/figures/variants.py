"""Variants (and controllers, and conditions) side by side, at one number of initial actions and
one sigma: each label's error over its finished traces and its completion; variants.png.

Drawn when the traces span at least two labels (`default`, `paper`, `default+broyden@hw`, ...)
and a single level of initial actions and of sigma -- a comparison such as `selfid sweep peers`
or `variants`; sweeps over a level have Figs. 9 and 10 instead. Each box and bar says its n.
Traces in waypoints mode are labels of their own (``default (waypoints)``): every trace of the
tables is in the figure.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from selfid_cli.report.runs import Run
from selfid_cli.report.style import BLUE, pyplot, save
from selfid_cli.report.tables import level


@dataclasses.dataclass
class VariantsFigure:
    paths: list[Path]
    labels: list[str]
    errors: list[list[float]]   # per label: the mean error (Eq. 7) of each finished trace, mm
    finished: list[int]
    runs: list[int]


def _label(r: Run) -> str:
    """A trace's label: its variant, and its mode when it stopped on each point (counted, not left out)."""
    return r.variant if r.mode == "path" else f"{r.variant} ({r.mode})"


def fig_variants(runs: list[Run], out: Path) -> VariantsFigure:
    traces = [r for r in runs if r.command != "explore"]
    labels = sorted({_label(r) for r in traces})
    if len(labels) < 2 or len({level(r) for r in traces}) != 1 or len({r.sigma for r in traces}) != 1:
        return VariantsFigure([], [], [], [], [])
    groups = {v: [r for r in traces if _label(r) == v] for v in labels}
    errors = [[e for r in groups[v] if r.finished and (e := r.error_mean()) is not None] for v in labels]
    finished = [sum(r.finished for r in groups[v]) for v in labels]
    totals = [len(groups[v]) for v in labels]
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 0.9 + 0.28 * len(labels)), sharey=True,
                                 gridspec_kw={"width_ratios": [2, 1]})
    y = np.arange(len(labels))[::-1]  # the first label on top
    filled = [i for i, e in enumerate(errors) if e]
    if filled:
        a1.boxplot([errors[i] for i in filled], positions=y[filled], orientation="horizontal", widths=0.6,
                   boxprops={"color": BLUE}, whiskerprops={"color": BLUE, "ls": "--"}, capprops={"color": BLUE},
                   medianprops={"color": BLUE}, flierprops={"marker": "+", "markeredgecolor": "red", "ms": 4})
    for yi, errs in zip(y, errors):
        a1.text(1.0, yi, f" n={len(errs)}", transform=a1.get_yaxis_transform(), va="center", fontsize=6,
                color="0.3", clip_on=False)
    a1.set_yticks(y, labels)
    a1.set_xlabel("mean error per trace, Eq. 7 (mm)")
    a1.set_title("Error (finished traces)")
    share = [100.0 * f / n if n else 0.0 for f, n in zip(finished, totals)]
    a2.barh(y, share, height=0.6, color=BLUE, alpha=0.8)
    for yi, s, f, n in zip(y, share, finished, totals):
        a2.text(min(s, 100.0) + 2, yi, f"{f}/{n}", va="center", fontsize=6, color="0.3")
    a2.set_xlim(0, 125)
    a2.set_xticks([0, 25, 50, 75, 100])
    a2.set_xlabel("traces finished (%)")
    a2.set_title("Completion")
    return VariantsFigure(save(fig, out, "variants"), labels, errors, finished, totals)
