"""The tables: runs.csv (one row per log), and summary.csv and summary.md (runs grouped by variant,
kind, initial actions and sigma; explore runs are left out, they trace nothing).

Each column says which traces it is over. The paper's metric is Eq. 7's mean over a trace's MPC
steps, averaged over the finished traces; beside it: the mean over all of a trace's steps
(adapting actions too), the same mean over segment 1 apart and over segments 2..T (segment 1 of a
trace anchored before exploration first recovers the exploration's drift: loop.anchor), the largest error at any step of any trace (finished or not), and on the
simulator how many traces finished by the true POM as well (report/metrics.py).
"""

from __future__ import annotations

import csv
from collections import defaultdict
from pathlib import Path

import numpy as np

from selfid_cli.report.runs import Run

RUN_FIELDS = ["log", "experiment", "command", "variant", "object", "trajectory", "initial", "model_initial", "sigma",
              "seed", "transfer_from_object", "status", "complete", "keypoints_reached", "keypoints_total",
              "keypoints_reached_true", "error_mean_mm", "error_max_mm", "error_true_mean_mm", "error_true_max_mm",
              "error_all_steps_mean_mm", "error_all_steps_max_mm", "error_all_steps_true_mean_mm",
              "error_segment1_mean_mm", "error_after_segment1_mean_mm", "explore_actions",
              "adapt_actions", "adapt_repeat_max", "mpc_steps", "reversal_rate", "dataset_points", "fit_seconds"]

# summary.md: (summary row key, column heading)
SUMMARY_COLUMNS = [("variant", "variant"), ("kind", "kind"), ("initial", "initial actions"), ("sigma", "sigma"),
                   ("finished", "finished"), ("finished_true", "finished (true POM)"),
                   ("error_mean_mm", "mean error mm (Eq. 7, finished)"),
                   ("error_true_mean_mm", "mean true error mm (finished)"),
                   ("error_all_steps_mean_mm", "mean error mm, all steps (finished)"),
                   ("error_segment1_mean_mm", "mean error mm, segment 1 (finished)"),
                   ("error_after_segment1_mean_mm", "mean error mm, segments 2+ (finished)"),
                   ("error_max_mm", "max error mm (finished)"),
                   ("error_max_all_traces_mm", "max error mm (all traces, all steps)"),
                   ("adapt_mean", "adapting mean (all)"), ("adapt_mean_finished", "adapting mean (finished)"),
                   ("adapt_median_finished", "adapting median (finished)"),
                   ("explore_mean", "exploratory mean (all)"), ("mpc_steps_mean", "MPC steps mean (all)"),
                   ("reversal_rate_mean", "control reversals (all)")]


def run_row(r: Run) -> dict:
    """The runs.csv row of one run."""
    return {"log": str(r.path), "experiment": r.experiment, "command": r.command, "variant": r.variant,
            "object": r.object, "trajectory": r.trajectory or "", "initial": r.initial, "model_initial": r.model_initial,
            "sigma": r.sigma, "seed": r.seed, "transfer_from_object": r.source_object or "", "status": r.status,
            "complete": r.complete, "keypoints_reached": r.reached, "keypoints_total": r.total,
            "keypoints_reached_true": r.true_reached, "error_mean_mm": r.error_mean(),
            "error_max_mm": r.error_max(), "error_true_mean_mm": r.error_mean(True), "error_true_max_mm": r.error_max(True),
            "error_all_steps_mean_mm": r.error_all(), "error_all_steps_max_mm": r.error_all(stat=np.max),
            "error_all_steps_true_mean_mm": r.error_all(True), "error_segment1_mean_mm": r.error_segment(True),
            "error_after_segment1_mean_mm": r.error_segment(False), "explore_actions": r.explore_actions,
            "adapt_actions": r.adapt_actions, "adapt_repeat_max": r.adapt_repeat_max, "mpc_steps": r.mpc_steps,
            "reversal_rate": r.reversal_rate, "dataset_points": r.metrics.get("dataset_points"),
            "fit_seconds": r.metrics.get("time_fit_s")}


def level(r: Run) -> int:
    """The initial actions a trace is grouped by: those behind its model (transfers: 0, their own)."""
    return r.initial if r.command == "transfer" else r.model_initial


def _group_key(r: Run) -> tuple:
    kind = "transfer" if r.command == "transfer" else "trace"
    # no sigma (logs older than RunInfo's sigma) is None: one group for all of them (sorted as 0)
    return (r.variant, kind, level(r), r.sigma)


def _mean_of_known(vals: list) -> float | None:
    v = [x for x in vals if x is not None]
    return float(np.mean(v)) if v else None


def _max_of_known(vals: list) -> float | None:
    v = [x for x in vals if x is not None]
    return max(v) if v else None


def summary_rows(runs: list[Run]) -> list[dict]:
    """One row per group; each column over the traces its name says (finished or all)."""
    groups: dict[tuple, list[Run]] = defaultdict(list)
    for r in runs:
        if r.command != "explore":
            groups[_group_key(r)].append(r)
    rows = []
    for key in sorted(groups, key=lambda k: (k[0], k[1], k[2], k[3] if k[3] is not None else 0)):
        rs = groups[key]
        done = [r for r in rs if r.finished]
        truth = [r.finished_true for r in rs]
        rows.append({
            "variant": key[0], "kind": key[1], "initial": key[2], "sigma": key[3],
            "runs": len(rs), "finished": len(done),
            "finished_true": None if any(t is None for t in truth) else sum(bool(t) for t in truth),
            "incomplete_logs": sum(not r.complete for r in rs),
            "error_mean_mm": _mean_of_known([r.error_mean() for r in done]),
            "error_true_mean_mm": _mean_of_known([r.error_mean(True) for r in done]),
            "error_all_steps_mean_mm": _mean_of_known([r.error_all() for r in done]),
            "error_segment1_mean_mm": _mean_of_known([r.error_segment(True) for r in done]),
            "error_after_segment1_mean_mm": _mean_of_known([r.error_segment(False) for r in done]),
            "error_max_mm": _max_of_known([r.error_max() for r in done]),
            "error_max_all_traces_mm": _max_of_known([r.error_all(stat=np.max) for r in rs]),
            "traces_max_over_2mm": sum(1 for r in done if (r.error_max() or 0) > 2.0),
            "adapt_mean": float(np.mean([r.adapt_actions for r in rs])),
            "adapt_median": float(np.median([r.adapt_actions for r in rs])),
            "adapt_mean_finished": float(np.mean([r.adapt_actions for r in done])) if done else None,
            "adapt_median_finished": float(np.median([r.adapt_actions for r in done])) if done else None,
            "explore_mean": float(np.mean([r.explore_actions for r in rs])),
            "mpc_steps_mean": float(np.mean([r.mpc_steps for r in rs])),
            "reversal_rate_mean": _mean_of_known([r.reversal_rate for r in rs]),
        })
    return rows


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.3f}" if abs(v) < 100 else f"{v:.0f}"
    return str(v)


def _cell(row: dict, key: str) -> str:
    if key in ("finished", "finished_true"):
        return "-" if row[key] is None else f"{row[key]}/{row['runs']}"
    return _fmt(row[key])


def summary_markdown(rows: list[dict]) -> str:
    lines = ["| " + " | ".join(c[1] for c in SUMMARY_COLUMNS) + " |", "|" + "---|" * len(SUMMARY_COLUMNS)]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row, key) for key, _ in SUMMARY_COLUMNS) + " |")
    return "\n".join(lines) + "\n"


def write_tables(runs: list[Run], out: Path) -> list[Path]:
    """runs.csv, and summary.csv and summary.md when any run traced."""
    with open(out / "runs.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=RUN_FIELDS)
        w.writeheader()
        for r in runs:
            w.writerow(run_row(r))
    paths = [out / "runs.csv"]
    rows = summary_rows(runs)
    if rows:
        with open(out / "summary.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        (out / "summary.md").write_text(summary_markdown(rows))
        paths += [out / "summary.csv", out / "summary.md"]
    return paths
