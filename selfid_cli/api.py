"""selfid from a script: the commands as functions, with typed requests and results (docs/api.md).

    from selfid_cli import api

    api.explore("sessions/a", object="apple", initial=20)
    outcome = api.trace("square", "sessions/a")
    print(outcome.status, outcome.metrics["error_mean_mm"])

``explore``, ``trace`` and ``transfer`` take the fields of their request (runs/requests.py:
``ExploreRequest``, ``TraceRequest``, ``TransferRequest``) as keyword arguments, or ``run`` takes
a request built beforehand; each returns an ``Outcome`` (the run's status, its metrics as in its
summary.json, its log). A bad input raises ``UserError`` (one line, the CLI's message) before
anything is written. ``report``, ``export`` and ``sweep`` are `selfid report`, `selfid export`
and `selfid sweep`.
"""

from __future__ import annotations

from selfid_cli.errors import ConfigError, StorageError, UserError
from selfid_cli.runs.lifecycle import Outcome
from selfid_cli.runs.plan import explore, run, trace, transfer
from selfid_cli.runs.requests import ExploreRequest, TraceRequest, TransferRequest


def report(inputs: list[str], out: str, skip_bad: bool = False, pool: bool = False,
           success_mm: list[float] | None = None):
    """`selfid report`: the tables and figures of the logs under ``inputs`` into ``out``; returns
    the paths written and the notes (``Report``)."""
    from selfid_cli.report import report as _report
    return _report(list(inputs), out, skip_bad=skip_bad, pool=pool, success_mm=success_mm)


def export(inputs: list[str], to: str, out: str):
    """`selfid export`: the runs under ``inputs`` as ROS 2 bags (``to="ros2"``), or their
    datasets and steps as arrays (``"npz"``, ``"csv"``), into ``out`` (nothing there overwritten)."""
    from selfid_cli.logs.export import export as _export
    return _export(list(inputs), to, out)


def sweep(experiment: str, jobs: int | None = None):
    """`selfid sweep`: every cell of an experiment file (a shipped name or a path); returns the
    ``SweepResult`` (each cell's status and metrics, as in the sweep's sweep.json)."""
    from selfid_cli.experiments.sweep import run_sweep
    return run_sweep(experiment, jobs=jobs, progress=False)


__all__ = ["explore", "trace", "transfer", "run", "report", "export", "sweep", "ExploreRequest", "TraceRequest",
           "TransferRequest", "Outcome", "UserError", "ConfigError", "StorageError"]
