"""Which logs a report reads: every .mcap named or under a named folder, read whole, each run once.

* A file that is not a selfid log -- empty, not MCAP, corrupt before its end, holding no run --
  is *bad*: the report names each one and refuses (``BadLogs``, exit 2) unless asked to skip
  them (``--skip-bad``), when it names each one it skipped. A log cut short by a killed run is not
  bad: it is read up to its tear and reported, marked incomplete. A log that stops short although
  its session's manifest records the run as ended (the log is closed before that record is made)
  was cut afterwards: it is bad, damaged.
* The same run reached twice -- one file through two paths (a relative and an absolute one, a
  symlink), or a copy of it -- counts once; the copies are named.
* Runs of different experiments (sweeps) are not pooled into one table unless asked (``--pool``):
  they set different things apart, and averages across them mean nothing. A run's experiment is
  the one its RunInfo names, or for older logs the sweep folder (sweep.json) it lies under; runs
  made by hand belong to none.
* Runs that differ in a recorded setting are never put in one row (``separate``): every setting
  of a run's configuration (its /run record, as dotted paths: ``sim.profile``,
  ``algorithm.learning.window``), its trace mode and scale are compared, and where runs that the
  tables would group together (same variant, kind, initial actions and sigma) differ, each
  setting that differs joins their label -- ``default [sim.profile=hardware]`` -- so tables and
  figures keep them apart. ``--pool`` pools them (with a note naming what differs).
"""

from __future__ import annotations

import dataclasses
import json
from collections import Counter
from pathlib import Path

from selfid_cli.errors import UserError
from selfid_cli.logs.reader import LogError, scan_log
from selfid_cli.report.runs import Run, load_run

NO_EXPERIMENT = "(runs made by hand)"


class BadLogs(UserError):
    """Logs that cannot be reported: one line each (``problems``)."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__(f"{len(problems)} log(s) cannot be read; remove them, or pass --skip-bad to report "
                         "without them")


@dataclasses.dataclass
class Collected:
    runs: list[Run]
    notes: list[str]     # one line per file skipped or counted once


def find_logs(inputs: list[str]) -> list[Path]:
    """Every .mcap log named or under a named folder, each file once (by its real path), sorted."""
    paths: dict[Path, Path] = {}
    for item in inputs:
        p = Path(item)
        if p.is_file():
            if p.suffix != ".mcap":
                raise UserError(f"{p}: not an MCAP log (expected a .mcap file, a session or a sweep folder)")
            found = [p]
        elif p.is_dir():
            found = sorted(p.rglob("*.mcap"))
            if not found:
                raise UserError(f"{p}: no MCAP logs in this folder")
        else:
            raise UserError(f"{p}: no such file or folder")
        for f in found:
            paths.setdefault(f.resolve(), f)
    return [paths[k] for k in sorted(paths)]


def _sweep_of(path: Path, cache: dict) -> str:
    """The experiment of the sweep folder (holding sweep.json) a log lies under, if any."""
    for folder in path.resolve().parents:
        if folder not in cache:
            try:
                cache[folder] = json.loads((folder / "sweep.json").read_text())["experiment"]["name"]
            except (OSError, ValueError, KeyError, TypeError):
                cache[folder] = None
        if cache[folder]:
            return cache[folder]
    return ""


def _recorded_end(path: Path) -> str | None:
    """How the session a log lies in (SESSION/runs/NAME.mcap) records its run as ended, or None
    (no session, or the run still 'running': its writer may have been killed)."""
    try:
        runs = json.loads((path.parent.parent / "manifest.json").read_text()).get("runs", [])
        status = next(r.get("status") for r in runs if isinstance(r, dict) and r.get("log") == f"runs/{path.name}")
    except (OSError, ValueError, AttributeError, StopIteration):
        return None
    return status if isinstance(status, str) and status not in ("running", "crashed") else None


def collect(inputs: list[str], skip_bad: bool = False, pool: bool = False) -> Collected:
    runs: list[Run] = []
    bad: list[str] = []
    notes: list[str] = []
    first: dict[tuple, Run] = {}
    sweeps: dict = {}
    for path in find_logs(inputs):
        try:
            scan = scan_log(path)
            ended = None if scan.finished or path.parent.name != "runs" else _recorded_end(path)
            if ended is not None:
                raise LogError(f"{path}: damaged: it stops at byte {scan.torn_at}, but its session records the run as "
                               f"{ended}, and a run's log is finished before that is recorded")
            run = load_run(path, scan)
        except LogError as exc:
            bad.append(str(exc))
            continue
        if run is None:
            bad.append(f"{path}: holds no run (no /run message): not a selfid log")
            continue
        run.experiment = run.experiment or _sweep_of(path, sweeps)
        kept = first.get(run.identity)
        if kept is None:
            first[run.identity] = run
            continue
        if (run.complete, len(run.z)) > (kept.complete, len(kept.z)):  # keep the fuller copy
            first[run.identity], run, kept = run, kept, run
        notes.append(f"{run.path}: the same run as {kept.path}; counted once")
    runs = list(first.values())
    if bad and not skip_bad:
        raise BadLogs(bad)
    notes = [f"skipped {line}" for line in bad] + notes
    if not runs:
        raise UserError("no runs in the given logs")
    experiments = Counter(r.experiment or NO_EXPERIMENT for r in runs)
    if len(experiments) > 1 and not pool:
        parts = ", ".join(f"{name} ({n} runs)" for name, n in sorted(experiments.items()))
        raise UserError(f"the logs hold runs of {len(experiments)} experiments: {parts}; report each apart, "
                        "or pass --pool to report them together")
    differ = separate(runs, pool)
    if differ and pool:
        notes.append(f"pooled runs that differ in {', '.join(differ)} (--pool)")
    return Collected(runs, notes)


# Settings the tables show already (the variant and its controller, sigma) or that describe the
# run rather than set it apart.
SHOWN = ("variant", "algorithm.variant", "algorithm.mpc.sigma", "algorithm.controller.kind")


def _group(r: Run) -> tuple:
    """What the tables group a run by (report/tables.py), before its settings."""
    from selfid_cli.report.tables import level
    return (r.variant, r.command == "transfer", level(r), r.sigma)


def separate(runs: list[Run], pool: bool = False) -> list[str]:
    """Label runs apart where they would share a row but differ in a setting; the settings that
    differ, in order. With ``pool`` the labels stay (the runs are pooled)."""
    groups: dict[tuple, list[Run]] = {}
    for r in runs:
        groups.setdefault(_group(r), []).append(r)
    differ: list[str] = []
    for rs in groups.values():
        paths = sorted({p for r in rs for p in r.settings} - set(SHOWN))
        varying = [p for p in paths if len({repr(r.settings.get(p)) for r in rs}) > 1]
        differ += [p for p in varying if p not in differ]
        if varying and not pool:
            for r in rs:
                r.variant += " [" + ", ".join(f"{p}={r.settings.get(p)}" for p in varying) + "]"
    return differ
