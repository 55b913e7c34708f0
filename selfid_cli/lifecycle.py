"""One owner of a command run's lifecycle, from a validated plan to a saved session.

``execute(plan)`` opens (or creates) the session, takes its lock, loads what the run starts from,
and runs the plan inside a ``CommandRun``: a context manager that registers the run, opens its
MCAP log and the plant on entry, and on exit -- whatever happened: finished, failed, Ctrl-C,
a signal -- closes the plant (torque off on the real hand), saves the dataset and the models,
writes the summary, finishes the log and records the run's status. The status is decided in one
place, ``settle_status``.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from selfid_cli import config as configmod
from selfid_cli.core.loop import Runner
from selfid_cli.core.model import Dataset, ManipulationModel
from selfid_cli.core.plant import GraspLost, Plant, PlantFault
from selfid_cli.core.records import EventKind, EventRecord, Record, RunStatus
from selfid_cli.core.trajectory import Trajectory
from selfid_cli.errors import UserError
from selfid_cli.mcaplog import McapLog, Mirror
from selfid_cli.plants import registry
from selfid_cli.runinfo import RunInfo
from selfid_cli.session import Session

Progress = Callable[[Record], None]


def no_progress(rec: Record) -> None:
    pass


@dataclasses.dataclass(frozen=True)
class RunPlan:
    """A command run, checked and ready: nothing has been written yet.

    create: the session's setup if the run creates the session (else it opens an existing one).
    start_from: (dataset, model) to start from instead of the session's own (a transfer).
    explore: initial exploratory actions to make before tracing when there is no model
        (0: fit the dataset as it is).
    trajectory: what to trace afterwards (None: explore only).
    """

    command: str
    session_dir: Path
    cfg: configmod.RunConfig
    obj: registry.ObjectRef
    seed: int
    info: RunInfo
    explore: int = 0
    trajectory: Trajectory | None = None
    create: dict | None = None
    provenance: dict | None = None
    start_from: tuple[Dataset | None, ManipulationModel | None] | None = None
    any_backend: bool = False


@dataclasses.dataclass
class Outcome:
    """The result of one command run."""

    session: Path
    run: dict
    status: RunStatus
    metrics: dict
    log: Path


def settle_status(state_status: RunStatus | None, exc: BaseException | None) -> tuple[RunStatus, str]:
    """How a run ended, from the loop's own verdict and what (if anything) was raised."""
    running = state_status in (None, RunStatus.RUNNING)
    if exc is None:
        return (RunStatus.FINISHED if running else state_status), ""  # type: ignore[return-value]
    if isinstance(exc, KeyboardInterrupt):
        return RunStatus.INTERRUPTED, "interrupted by the user (Ctrl-C)"
    if isinstance(exc, SystemExit):
        return RunStatus.INTERRUPTED, f"terminated by a signal (exit {exc.code})"
    if isinstance(exc, PlantFault):
        if not running:
            return state_status, str(exc)  # type: ignore[return-value]
        return (RunStatus.GRASP_LOST if isinstance(exc, GraspLost) else RunStatus.FAULT), str(exc)
    if isinstance(exc, UserError):
        return RunStatus.FAILED, str(exc)
    return RunStatus.FAILED, f"{type(exc).__name__}: {exc}"


class _Tee:
    """Records to the log and to the progress display."""

    def __init__(self, log: McapLog, progress: Progress):
        self.log, self.progress = log, progress

    def __call__(self, rec: Record) -> None:
        self.log(rec)
        self.progress(rec)


class CommandRun:
    """The run of one plan on an open, locked session (see the module docstring)."""

    def __init__(self, session: Session, plan: RunPlan, progress: Progress,
                 dataset: Dataset | None, model: ManipulationModel | None, live: Mirror | None = None):
        self.session, self.plan, self.progress, self.live = session, plan, progress, live
        self.dataset, self.model = dataset, model
        self.runner: Runner | None = None
        self.plant: Plant | None = None
        self.setup_failure: PlantFault | None = None
        self.outcome: Outcome | None = None
        self.log: McapLog | None = None
        self.t_start = time.perf_counter()

    def __enter__(self) -> CommandRun:
        plan = self.plan
        info = dataclasses.replace(plan.info, session=str(self.session.path))
        self.run = self.session.begin_run(plan.command, info.to_dict())
        info = dataclasses.replace(info, run=self.run["name"])
        self.log_path = self.session.log_path(self.run)
        try:
            self.log = McapLog(self.log_path, mirror=self.live)
            plant_seed, alg_seed = np.random.SeedSequence([plan.seed, self.run["id"]]).spawn(2)
            self.log.run_info(plan.command, plan.cfg.algorithm.variant, plan.seed,
                              {**info.to_dict(), "config": configmod.snapshot(plan.cfg)})
            try:
                self.plant = registry.make_plant(plan.cfg.backend, plan.cfg.plant, plan.obj.spec, plant_seed,
                                                 int(self.session.setup.get("seed", 0)))
            except PlantFault as exc:  # e.g. the start grasp did not hold
                self.setup_failure = exc
                status, _ = settle_status(None, exc)
                self.log(EventRecord(0, EventKind.TRACE_FAILED, f"{status}: {exc}", {"status": status}))
                return self
            self.runner = Runner(self.plant, plan.cfg.algorithm, np.random.default_rng(alg_seed),
                                 _Tee(self.log, self.progress), dataset=self.dataset, model=self.model)
        except BaseException as exc:
            self.__exit__(type(exc), exc, None)
            raise
        return self

    def body(self) -> None:
        """What the plan asks of the runner: explore (or fit) when there is no model, then trace."""
        r, plan = self.runner, self.plan
        if r is None:  # the plant could not be built: nothing to run
            return
        if r.model is None:
            if plan.explore == 0 and len(r.dataset) >= 2:
                r.fit()
            else:
                r.explore(plan.explore)
        if plan.trajectory is not None:
            r.trace(plan.trajectory)

    def __exit__(self, exc_type: Any, exc: BaseException | None, tb: Any) -> bool:
        r = self.runner
        status, reason = settle_status(r.state.status if r is not None else None, exc or self.setup_failure)
        try:
            if r is not None:
                if exc is not None and not isinstance(exc, PlantFault):
                    r.state.status, r.state.reason = status, reason
                    if status == RunStatus.INTERRUPTED:
                        r.event(EventKind.INTERRUPTED, f"stopped: {reason}")
                    else:
                        r.event(EventKind.TRACE_FAILED, f"{status}: {reason}", status=status)
            elif exc is not None and self.log is not None:
                kind = EventKind.INTERRUPTED if status == RunStatus.INTERRUPTED else EventKind.TRACE_FAILED
                self.log(EventRecord(0, kind, f"setup: {reason}", {"status": status}))
        finally:
            self._close(status, reason)
        # a fault of the plant and Ctrl-C are outcomes of the run; anything else goes on up
        return isinstance(exc, (PlantFault, KeyboardInterrupt))

    def _close(self, status: RunStatus, reason: str) -> None:
        r = self.runner
        metrics = r.state.summary() if r is not None else {"status": status, "reason": reason}
        metrics["status"] = status
        if reason and not metrics.get("reason"):
            metrics["reason"] = reason
        metrics["wall_time_s"] = time.perf_counter() - self.t_start
        try:
            if self.plant is not None:
                self.plant.close()
        finally:
            try:
                if r is not None:
                    metrics["dataset_points"] = len(r.dataset)
                    self.session.save_model(r.dataset, r.model)
            finally:
                try:
                    if self.log is not None:
                        self.log.summary(metrics)
                finally:
                    if self.log is not None:
                        self.log.close()
                    self.session.end_run(self.run, status, metrics)
                    self.outcome = Outcome(self.session.path, self.run, status, metrics, self.log_path)


def _open_session(plan: RunPlan) -> Session:
    if plan.create is not None:
        return Session.create(plan.session_dir, plan.create, configmod.snapshot(plan.cfg), plan.provenance)
    return Session.open(plan.session_dir)


def execute(plan: RunPlan, progress: Progress = no_progress, live: Mirror | None = None) -> Outcome:
    """Run a plan: open or create its session, lock it, load, run, save (see CommandRun).
    ``live``: a mirror of the run's log (a selfid_cli.livestream.LiveStream), or None."""
    session = _open_session(plan)
    with session.lock():
        if plan.start_from is not None:
            dataset, model = plan.start_from
            if plan.create is not None and dataset is not None:
                session.save_model(dataset, model)  # the new session starts as a copy of the source
        elif plan.create is not None:
            dataset, model = None, None
        else:
            session.check_compatible(plan.cfg.backend, registry.get(plan.cfg.backend).control_dim,
                                     plan.cfg.algorithm.model.pom_dims, plan.any_backend)
            dataset, model = session.load_dataset(), session.load_model()
            if model is None and plan.explore < 2 and (dataset is None or len(dataset) < 2):
                raise UserError(f"{session.path}: the session has no model; explore first or pass --initial N (N >= 2)")
        info = plan.info
        if model is not None and plan.trajectory is not None:  # traced with a model it was given
            info = dataclasses.replace(info, initial=0, model_points=len(dataset) if dataset is not None else 0)
        elif plan.start_from is None:
            info = dataclasses.replace(info, model_from=None)
        run = CommandRun(session, dataclasses.replace(plan, info=info), progress, dataset, model, live)
        with run:
            run.body()
    assert run.outcome is not None
    return run.outcome
