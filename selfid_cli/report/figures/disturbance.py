"""The disturbance scenario (e.g. configs/scenarios/bump.yaml): traces during which the plant
reported an event (a bump) are lined up on it. disturbance.md/.csv: per variant, the error
before the event, its peak after, the MPC steps until it is back under gamma, and the adapting
actions spent recovering; disturbance.png: the median error against MPC steps from the event.

Recovery counts MPC steps from the event to the first step, after the error passed gamma, whose
error is under gamma again (0 when the error never passed gamma; the trace ending first: not
recovered). Actions spent recovering are the adapting actions between the event and that step.
"""

from __future__ import annotations

import csv
import dataclasses
from collections import defaultdict
from pathlib import Path

import numpy as np

from selfid_cli.core.records import Phase
from selfid_cli.report.runs import Run
from selfid_cli.report.style import pyplot, save, variant_colors
from selfid_cli.report.tables import _fmt

WINDOW = (-10, 40)  # MPC steps before and after the event shown in the figure


@dataclasses.dataclass
class Recovery:
    """One disturbed trace."""

    before_mm: float | None        # mean error of the MPC steps before the event
    peak_mm: float | None          # largest error after it
    steps: int | None              # MPC steps until the error is under gamma again (0: it never passed it; None: never back)
    adapt: int                     # adapting actions between the event and then (or the end)
    updates_triggered: bool        # did the error pass gamma at all after the event
    finished: bool


def recovery(r: Run) -> Recovery | None:
    """How ``r`` came back from its first plant event during the trace; None if it had none."""
    if not r.disturbed_at or not len(r.errors) or r.gamma is None:
        return None
    at = r.disturbed_at[0]
    after = r.error_t >= at
    if not after.any() or not (~after).any():
        return None  # the event came before the trace started or after it ended
    err_after, t_after = r.errors[after], r.error_t[after]
    over = np.flatnonzero(err_after > r.gamma)
    if len(over):
        under = np.flatnonzero(err_after[over[0]:] <= r.gamma)
        back = int(over[0] + under[0]) if len(under) else None
        steps = None if back is None else back + 1
        end_t = int(t_after[back]) if back is not None else len(r.phases)
    else:
        steps, end_t = 0, at
    adapt = sum(1 for p in r.phases[at:end_t] if p == Phase.ADAPT)
    return Recovery(before_mm=float(np.mean(r.errors[~after])), peak_mm=float(err_after.max()),
                    steps=steps, adapt=adapt, updates_triggered=bool(len(over)), finished=r.finished)


def disturbance_rows(runs: list[Run]) -> list[dict]:
    """One row per variant over its disturbed traces."""
    groups: dict[str, list[Recovery]] = defaultdict(list)
    for r in runs:
        rec = recovery(r)
        if rec is not None:
            groups[r.variant].append(rec)
    rows = []
    for v in sorted(groups):
        rs = groups[v]
        passed = [x for x in rs if x.updates_triggered]
        steps = [x.steps for x in passed if x.steps is not None]
        rows.append({"variant": v, "traces": len(rs), "finished": sum(x.finished for x in rs),
                     "passed_gamma": len(passed), "recovered": len(steps),
                     "error_before_mm": float(np.mean([x.before_mm for x in rs])),
                     "peak_after_mm": float(np.mean([x.peak_mm for x in rs])),
                     "steps_to_recover_median": float(np.median(steps)) if steps else None,
                     "adapt_recovering_mean": float(np.mean([x.adapt for x in rs]))})
    return rows


COLUMNS = [("variant", "variant"), ("traces", "traces"), ("finished", "finished"),
           ("passed_gamma", "error passed gamma"), ("recovered", "of these, back under gamma"),
           ("error_before_mm", "mean error before mm"), ("peak_after_mm", "mean peak after mm"),
           ("steps_to_recover_median", "their MPC steps to recover (median)"),
           ("adapt_recovering_mean", "adapting actions recovering (mean)")]


@dataclasses.dataclass
class DisturbanceFigure:
    paths: list[Path]
    rows: list[dict]
    steps: np.ndarray                                            # MPC steps from the event
    median: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)  # per variant, nan where no trace


def fig_disturbance(runs: list[Run], out: Path) -> DisturbanceFigure:
    rows = disturbance_rows(runs)
    steps = np.arange(WINDOW[0], WINDOW[1] + 1)
    if not rows:
        return DisturbanceFigure([], [], steps)
    paths = [out / "disturbance.csv", out / "disturbance.md"]
    with open(paths[0], "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=[k for k, _ in COLUMNS])
        w.writeheader()
        w.writerows(rows)
    lines = ["| " + " | ".join(h for _, h in COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(_fmt(row[k]) for k, _ in COLUMNS) + " |" for row in rows]
    paths[1].write_text("\n".join(lines) + "\n")

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    variants = [row["variant"] for row in rows]
    colors = variant_colors(variants)
    median: dict[str, np.ndarray] = {}
    gammas = set()
    for v in variants:
        curves = []
        for r in runs:
            if r.variant != v or recovery(r) is None:
                continue
            gammas.add(r.gamma)
            first = int(np.flatnonzero(r.error_t >= r.disturbed_at[0])[0])  # the first MPC step after the event
            c = np.full(len(steps), np.nan)
            for k, s in enumerate(steps):
                if 0 <= first + s < len(r.errors):
                    c[k] = r.errors[first + s]
            curves.append(c)
        stack = np.array(curves)
        with np.errstate(all="ignore"):
            counts = np.sum(~np.isnan(stack), axis=0)
            med = np.array([np.nanmedian(stack[:, k]) if counts[k] else np.nan for k in range(len(steps))])
        median[v] = med
        ax.plot(steps, med, "-", color=colors[v], label=f"{v} (median of {len(curves)})")
        lo = [np.nanpercentile(stack[:, k], 25) if counts[k] else np.nan for k in range(len(steps))]
        hi = [np.nanpercentile(stack[:, k], 75) if counts[k] else np.nan for k in range(len(steps))]
        ax.fill_between(steps, lo, hi, color=colors[v], alpha=0.2, lw=0)
    for g in sorted(x for x in gammas if x is not None):
        ax.axhline(g, color="black", ls=":", lw=0.8, label=f"γ = {g:g} mm")
    ax.axvline(-0.5, color="gray", lw=0.8)
    known = [g for g in gammas if g is not None]
    if known:  # a trace that ran away would squash the others: the view stops at 4 gamma
        ax.set_ylim(0, 4 * max(known))
    ax.set_xlabel("MPC steps from the disturbance")
    ax.set_ylabel("manipulation error (mm), median and 25-75 %")
    ax.set_title("Recovery from a disturbance")
    ax.legend(frameon=False, loc="best")
    return DisturbanceFigure(paths + save(fig, out, "disturbance"), rows, steps, median)
