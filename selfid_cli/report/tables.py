"""The tables: runs.csv (one row per log), and summary.csv and summary.md (runs grouped by variant,
kind, initial actions and sigma; explore runs are left out, they trace nothing)."""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from selfid_cli.report.runs import Run

RUN_FIELDS = ["log", "command", "variant", "object", "trajectory", "initial", "sigma", "seed", "transfer_from_object",
              "status", "complete", "keypoints_reached", "keypoints_total", "error_mean_mm", "error_max_mm",
              "error_true_mean_mm", "error_true_max_mm", "explore_actions", "adapt_actions", "mpc_steps", "reversal_rate"]

# summary.md: (summary row key, column heading)
SUMMARY_COLUMNS = [("variant", "variant"), ("kind", "kind"), ("initial", "initial"), ("sigma", "sigma"),
                   ("finished", "finished"), ("error_mean_mm", "mean error mm"),
                   ("error_true_mean_mm", "mean true error mm"), ("error_max_mm", "max error mm"),
                   ("adapt_mean", "adapting mean"), ("adapt_median", "adapting median"),
                   ("explore_mean", "exploratory mean"), ("mpc_steps_mean", "MPC steps mean"),
                   ("reversal_rate_mean", "control reversals")]


def run_row(r: Run) -> dict:
    """The runs.csv row of one run."""
    return {"log": str(r.path), "command": r.command, "variant": r.variant, "object": r.object,
            "trajectory": r.trajectory or "", "initial": r.initial, "sigma": r.sigma, "seed": r.seed,
            "transfer_from_object": r.source_object or "", "status": r.status, "complete": r.complete,
            "keypoints_reached": r.reached, "keypoints_total": r.total, "error_mean_mm": r.error_mean(),
            "error_max_mm": r.error_max(), "error_true_mean_mm": r.error_mean(True), "error_true_max_mm": r.error_max(True),
            "explore_actions": r.explore_actions, "adapt_actions": r.adapt_actions, "mpc_steps": r.mpc_steps,
            "reversal_rate": r.reversal_rate}


def _group_key(r: Run) -> tuple:
    kind = "transfer" if r.command == "transfer" else "trace"
    # no sigma as nan, a float, so that the key sorts (as 0) beside the sigmas
    return (r.variant, kind, r.initial, r.sigma if r.sigma is not None else float("nan"))


def _mean_of_known(vals: list) -> float | None:
    v = [x for x in vals if x is not None]
    return float(np.mean(v)) if v else None


def summary_rows(runs: list[Run]) -> list[dict]:
    """One row per group; error columns over the finished runs, action counts over all."""
    groups: dict[tuple, list[Run]] = defaultdict(list)
    for r in runs:
        if r.command != "explore":
            groups[_group_key(r)].append(r)
    rows = []
    for key in sorted(groups, key=lambda k: (k[0], k[1], k[2], k[3] if not math.isnan(k[3]) else 0)):
        rs = groups[key]
        done = [r for r in rs if r.finished]
        rows.append({
            "variant": key[0], "kind": key[1], "initial": key[2], "sigma": None if math.isnan(key[3]) else key[3],
            "runs": len(rs), "finished": len(done),
            "incomplete_logs": sum(not r.complete for r in rs),
            "error_mean_mm": _mean_of_known([r.error_mean() for r in done]),
            "error_true_mean_mm": _mean_of_known([r.error_mean(True) for r in done]),
            "error_max_mm": max((m for m in (r.error_max() for r in done) if m is not None), default=None),
            "traces_max_over_2mm": sum(1 for r in done if (r.error_max() or 0) > 2.0),
            "adapt_mean": float(np.mean([r.adapt_actions for r in rs])),
            "adapt_median": float(np.median([r.adapt_actions for r in rs])),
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


def summary_markdown(rows: list[dict]) -> str:
    lines = ["| " + " | ".join(c[1] for c in SUMMARY_COLUMNS) + " |", "|" + "---|" * len(SUMMARY_COLUMNS)]
    for row in rows:
        vals = [f"{row['finished']}/{row['runs']}" if key == "finished" else _fmt(row[key]) for key, _ in SUMMARY_COLUMNS]
        lines.append("| " + " | ".join(vals) + " |")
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
