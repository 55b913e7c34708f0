"""The waypoint tables: waypoints.csv (one row per waypoint of every waypoints-mode run) and
waypoints.md (runs grouped by variant, mode and trajectory: final errors, success rate at each
tolerance, steps per waypoint).

A waypoint's final error is the distance in the plane from the measured POM to it when it was
recorded (waypoints mode: after it settled or its budget ran out). Traces in path mode are given
beside them for comparison: their "final error" at a keypoint is the POM's distance from it at
the step it counted as reached (within alpha), and their steps are the MPC steps spent on it.
"""

from __future__ import annotations

import csv
from collections import defaultdict
from pathlib import Path

import numpy as np

from selfid_cli.report.runs import Run

WAYPOINT_FIELDS = ["log", "variant", "object", "trajectory", "scale", "seed", "index", "target_x_mm", "target_y_mm",
                   "error_mm", "error_true_mm", "steps", "settled", "time_s"]


def _points(r: Run) -> tuple[list[float], list[float | None], list[int], list[bool]]:
    """(final errors, true final errors, steps, settled) of a run's points, whichever mode."""
    if r.mode == "waypoints":
        return ([w["error"] for w in r.waypoints], [w.get("error_true") for w in r.waypoints],
                [w["steps"] for w in r.waypoints], [bool(w["settled"]) for w in r.waypoints])
    n = len(r.keypoint_errors)
    trues: list[float | None] = r.keypoint_errors_true if len(r.keypoint_errors_true) == n else [None] * n
    return r.keypoint_errors, trues, r.keypoint_steps, [True] * n


def waypoint_rows(runs: list[Run], success_mm: list[float]) -> list[dict]:
    """One row per (variant, mode, trajectory) over the runs that trace (explore runs left out)."""
    groups: dict[tuple, list[Run]] = defaultdict(list)
    for r in runs:
        if r.command != "explore" and r.total > 0:  # every trace that started, points reached or not
            groups[(r.variant, r.mode, r.trajectory or "")].append(r)
    rows = []
    for key in sorted(groups):
        rs = groups[key]
        errs: list[float] = []
        trues: list[float] = []
        steps: list[int] = []
        settled: list[bool] = []
        for r in rs:
            e, t, s, ok = _points(r)
            errs += e
            trues += [x for x in t if x is not None]
            steps += s
            settled += ok
        planned = sum(r.total for r in rs)
        if not errs:
            continue
        row = {"variant": key[0], "mode": key[1], "trajectory": key[2], "runs": len(rs),
               "finished": sum(r.finished for r in rs), "points": len(errs), "points_planned": planned,
               "settled": sum(settled), "error_mean_mm": float(np.mean(errs)), "error_max_mm": float(np.max(errs)),
               "error_true_mean_mm": float(np.mean(trues)) if trues else None,
               "steps_mean": float(np.mean(steps)), "steps_max": int(np.max(steps))}
        for tol in success_mm:
            # over the points planned: a point never reached (a failed trace) is no success
            row[f"success_{tol:g}mm"] = sum(e < tol for e in errs) / planned if planned else None
        rows.append(row)
    return rows


def waypoints_markdown(rows: list[dict], success_mm: list[float]) -> str:
    head = ["variant", "mode", "trajectory", "runs (finished)", "points", "settled", "final error mean mm",
            "final error max mm", "true mean mm", *[f"success < {t:g} mm" for t in success_mm], "steps per point (max)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        true = "-" if r["error_true_mean_mm"] is None else f"{r['error_true_mean_mm']:.3f}"
        vals = [r["variant"], r["mode"], r["trajectory"], f"{r['runs']} ({r['finished']})",
                f"{r['points']}/{r['points_planned']}", str(r["settled"]) if r["mode"] == "waypoints" else "-",
                f"{r['error_mean_mm']:.3f}", f"{r['error_max_mm']:.3f}", true,
                *[f"{100 * r[f'success_{t:g}mm']:.0f} %" for t in success_mm],
                f"{r['steps_mean']:.1f} ({r['steps_max']})"]
        lines.append("| " + " | ".join(vals) + " |")
    return "\n".join(lines) + "\n"


def write_waypoint_tables(runs: list[Run], out: Path, success_mm: list[float]) -> list[Path]:
    """waypoints.csv when any run was in waypoints mode; waypoints.md when any run has points."""
    paths = []
    wp_runs = [r for r in runs if r.waypoints]
    if wp_runs:
        with open(out / "waypoints.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=WAYPOINT_FIELDS)
            w.writeheader()
            for r in wp_runs:
                for p in r.waypoints:
                    w.writerow({"log": str(r.path), "variant": r.variant, "object": r.object,
                                "trajectory": r.trajectory or "", "scale": r.scale, "seed": r.seed, "index": p["index"],
                                "target_x_mm": p["target"][0], "target_y_mm": p["target"][1], "error_mm": p["error"],
                                "error_true_mm": p.get("error_true"), "steps": p["steps"], "settled": p["settled"],
                                "time_s": p["time_s"]})
        paths.append(out / "waypoints.csv")
    rows = waypoint_rows(runs, success_mm)
    if wp_runs and rows:
        (out / "waypoints.md").write_text(waypoints_markdown(rows, success_mm))
        paths.append(out / "waypoints.md")
    return paths
