"""`selfid report RUNS... --out DIR`: the paper's figures and a summary table, from MCAP logs only.

Every number comes from the logs (see selfid_cli.logs.writer): what a run was (/run), every control
with its phase (/control), every POM observation (/observation), the reference and error at each
MPC step (/reference) and the events. A log of a crashed run (no /summary, a torn tail) is still
read up to its last complete step and reported, marked "incomplete"; a damaged one, or a file
that is no log, is named and refused unless skipped, a run found twice counts once, and runs of
different experiments are not pooled unless asked (report/inputs.py).

Figures (PNG and PDF), in the style of the paper:
  overlays_<variant>.png     reference (green), executed path (blue), keypoints (red), exploratory
                             (black x) and adapting (magenta triangles) actions where they happened
                             (Figs. 1, 4, 8)
  initial_actions.png        manipulation error and adapting actions vs initial actions (Fig. 9)
  sigma.png                  adapting actions vs the MPC optimization scale (Fig. 10)
  transfer_<variant>.png     error and exploratory actions per target object beside the source (Fig. 11)
  disturbance.png            recovery from a plant event (a knock mid-trace): error and steps
                             around it, with its own table (disturbance.md)
  variants.png               a comparison's rows side by side: each row's error over its
                             finished traces and how many finished
Tables: runs.csv (one row per log), summary.csv and summary.md (grouped); with runs in waypoints
mode, waypoints.csv (one row per waypoint) and waypoints.md (final errors, success rate at each
tolerance of ``success_mm``, steps per waypoint; path-mode traces beside them).

Modules: runs (logs -> Run), tables, style (the look shared by the figures) and figures (one
module per figure, listed in figures.FIGURES).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from selfid_cli.errors import UserError
from selfid_cli.report.figures import FIGURES
from selfid_cli.report.inputs import BadLogs, collect
from selfid_cli.report.runs import load_run, load_runs
from selfid_cli.report.tables import summary_rows, write_tables
from selfid_cli.report.waypoints import write_waypoint_tables

__all__ = ["BadLogs", "load_run", "load_runs", "report", "summary_rows"]


@dataclasses.dataclass
class Report:
    written: list[Path]
    notes: list[str]   # a line for each file skipped or counted once


def report(inputs: list[str], out_dir: str, skip_bad: bool = False, pool: bool = False,
           success_mm: list[float] | None = None) -> Report:
    """Read every log in ``inputs``, write the tables and figures into ``out_dir``.
    ``success_mm``: the tolerances of the waypoint tables' success rates (default 0.5 and 1 mm)."""
    success = [0.5, 1.0] if not success_mm else list(success_mm)
    for tol in success:
        if not tol > 0:
            raise UserError(f"--success-mm must be > 0, got {tol}")
    got = collect(inputs, skip_bad=skip_bad, pool=pool)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise UserError(f"{out}: exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    written = write_tables(got.runs, out)
    written += write_waypoint_tables(got.runs, out, success)
    for figure in FIGURES:
        written += figure(got.runs, out).paths
    return Report(written, got.notes)
