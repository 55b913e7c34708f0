"""A progress bar driven by the loop's records (rich), and the end-of-run summary text."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING

from selfid_cli.core.records import ControlRecord, EventRecord, Record, ReferenceRecord
from selfid_cli.store.durable import jsonable

if TYPE_CHECKING:  # rich's progress bar is imported only when one is shown
    from rich.console import Console
    from rich.progress import Progress, TaskID


class RunProgress:
    """Shows exploration (actions done of N) and tracing (keypoints reached of T)."""

    def __init__(self, console: Console, enabled: bool = True):
        self.console = console
        self.enabled = enabled
        self.bar: Progress | None = None
        if enabled:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
            self.bar = Progress(TextColumn("{task.description:<10}"), BarColumn(), MofNCompleteColumn(),
                                TextColumn("{task.fields[info]}"), TimeElapsedColumn(), console=console,
                                transient=False)
        self.task: TaskID | None = None
        self.adapt = 0
        self.steps = 0

    def __enter__(self):
        if self.bar is not None:
            self.bar.__enter__()
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)

    def __call__(self, rec: Record) -> None:
        if self.bar is None:
            return
        if isinstance(rec, EventRecord):
            if rec.kind == "explore_started":
                total = rec.data.get("d", 0) + rec.data.get("a", 0)
                self.task = self.bar.add_task("explore", total=total, info="")
            elif rec.kind == "trace_started":
                if self.task is not None:
                    self.bar.update(self.task, completed=self.bar.tasks[self.task].total)
                self.task = self.bar.add_task("trace", total=len(rec.data.get("keypoints", [])), info="")
            elif rec.kind == "keypoint_reached" and self.task is not None:
                self.bar.update(self.task, completed=rec.data["index"])
        elif isinstance(rec, ControlRecord) and self.task is not None:
            if rec.phase == "explore":
                self.bar.advance(self.task)
            elif rec.phase == "adapt":
                self.adapt += 1
            else:
                self.steps += 1
        elif isinstance(rec, ReferenceRecord) and self.task is not None:
            self.bar.update(self.task, info=f"error {rec.error:5.2f} mm  steps {self.steps}  adapting {self.adapt}")


def _mm(v) -> str:
    return "-" if v is None else f"{v:.3f} mm"


def summary_lines(outcome) -> list[str]:
    m = outcome.metrics
    info = outcome.run.get("info", {})
    lines = [f"session   {outcome.session}   run {outcome.run['name']}   variant {info.get('variant')}   "
             f"backend {info.get('backend')}   object {info.get('object')}"]
    status = m.get("status")
    reason = f" ({m['reason']})" if m.get("reason") else ""
    steps = "MPC steps" if info.get("controller", "mpc") == "mpc" else f"{info.get('controller')} steps"
    lines.append(f"status    {status}{reason}")
    if m.get("waypoints"):
        scale = f"   scale {info.get('scale'):g}" if info.get("scale", 1.0) != 1.0 else ""
        lines.append(f"waypoints {m.get('waypoints_settled')}/{m.get('keypoints_total')} settled"
                     f"   trajectory {info.get('trajectory')}{scale}   {m['waypoint_steps_mean']:.1f} {steps} per waypoint")
        lines.append(f"final     mean {_mm(m.get('waypoint_error_mean_mm'))}  max {_mm(m.get('waypoint_error_max_mm'))}"
                     "  (measured POM to the waypoint when recorded)")
        if m.get("waypoint_error_true_mean_mm") is not None:
            lines.append(f"          mean {_mm(m.get('waypoint_error_true_mean_mm'))}  (true POM)")
    elif m.get("keypoints_total"):
        lines.append(f"keypoints {m.get('keypoints_reached')}/{m.get('keypoints_total')} reached"
                     f"   trajectory {info.get('trajectory')}")
        lines.append(f"error     mean {_mm(m.get('error_mean_mm'))}  max {_mm(m.get('error_max_mm'))}  (measured POM, Eq. 7)")
        if m.get("error_true_mean_mm") is not None:
            lines.append(f"          mean {_mm(m.get('error_true_mean_mm'))}  max {_mm(m.get('error_true_max_mm'))}  (true POM)")
    lines.append(f"actions   {m.get('explore_actions', 0)} exploratory, {m.get('adapt_actions', 0)} adapting "
                 f"({m.get('updates', 0)} updates), {m.get('mpc_steps', 0)} {steps}; dataset {m.get('dataset_points', 0)} points")
    if m.get("wall_time_s") is not None:
        lines.append(f"time      {m['wall_time_s']:.2f} s  (plant {m.get('time_plant_s', 0):.2f} s, "
                     f"model fitting {m.get('time_fit_s', 0):.2f} s, MPC {m.get('time_mpc_s', 0):.2f} s)")
    if m.get("joined") is False:
        lines.append("dataset   not joined: this run's points are not in the session (--apart, or another backend)")
    lines.append(f"log       {outcome.log}")
    return lines


def summary_json(outcome) -> str:
    """The run's summary as one JSON object: session, run (its manifest entry), status, metrics,
    log, and the signal that stopped it (null if none)."""
    from selfid_cli.runs import signals
    return json.dumps(jsonable({"session": outcome.session, "run": outcome.run, "status": outcome.status,
                              "metrics": outcome.metrics, "log": outcome.log,
                              "signal": None if outcome.signal is None else signals.name(outcome.signal)}),
                      allow_nan=False)
