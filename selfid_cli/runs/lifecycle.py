"""One owner of a command run's lifecycle, from a validated plan to a saved session.

``execute(plan)`` opens the session, takes its lock, and only then reads what the run starts
from (dataset, model, the journal's points of runs that never saved); then it sets up the plant
(``_bring_up``), and only once the plant is up does it write anything: a setup that fails before
any action -- a port that cannot be opened, a servo that does not take its configuration --
leaves no run behind, the session as it was (a new session is created only after its plant is
up, so none is left either), and is one line (a ``UserError``, exit 2, or a ``SetupError``, exit
1). A start grasp that does not hold (a ``PlantFault`` with an outcome: grasp_lost, ...) is the
run's result and recorded, as a sweep counts it. The plan then runs inside a ``CommandRun``: a
context manager that registers the run, opens its MCAP log and its journal on entry, and on
exit -- whatever happened: finished, failed, Ctrl-C, SIGTERM or SIGHUP -- closes the plant
(torque off on the real hand), saves the dataset and the models, writes the summary, finishes
the log and records the run's status. The status is decided in ``settle_status``; a save that
fails makes the run 'failed', never 'finished', and is raised afterwards as one ``StorageError``.

Every dataset point is in the journal before the log's record of the action that made it is
flushed, so whatever a killed run's log shows it did is in the session (journal.py).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from selfid_cli.config import run as configmod
from selfid_cli.core.loop import Runner
from selfid_cli.core.model import Dataset, ManipulationModel
from selfid_cli.core.plant import Plant, PlantFault
from selfid_cli.core.records import ControlRecord, EventKind, EventRecord, ObservationRecord, Phase, Record, RunStatus
from selfid_cli.core.trajectory import Trajectory
from selfid_cli.errors import SetupError, StorageError, UserError
from selfid_cli.logs.writer import McapLog, Mirror
from selfid_cli.plants import registry
from selfid_cli.runs import signals
from selfid_cli.runs.reach import guard_reach
from selfid_cli.runs.runinfo import RunInfo
from selfid_cli.runs.status import settle_status
from selfid_cli.store.durable import folder_syncs_deferred, jsonable, writing
from selfid_cli.store.journal import JournalWriter, Point
from selfid_cli.store.session import Session

Progress = Callable[[Record], None]



def no_progress(rec: Record) -> None:
    pass


@dataclasses.dataclass(frozen=True)
class RunPlan:
    """A command run, checked and ready: nothing has been written yet.

    create: the session's setup if the run creates the session (else it opens an existing one).
    start_from: (dataset, model) to start from instead of the session's own (a transfer).
    explore: initial exploratory actions to make (explore; trace when there is no model; 0:
        fit the dataset as it is).
    trajectory: what to trace afterwards (None: explore only).
    join: the run's points join the session's dataset and model (False: ``--apart``, or a model
        used on another backend: the run is logged and recorded, the dataset and model stay as they were).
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
    start_from: tuple[Dataset | None, ManipulationModel | None] | None = None
    any_backend: bool = False
    join: bool = True
    force: bool = False


@dataclasses.dataclass
class Outcome:
    """The result of one command run. signal: the signal that stopped it; late_signal: one that
    arrived while it was being saved (held until the save was done)."""

    session: Path
    run: dict
    status: RunStatus
    metrics: dict
    log: Path
    signal: int | None = None
    late_signal: int | None = None


@dataclasses.dataclass
class Setup:
    """A plant set up for a run (or the start grasp's outcome that ended it: ``failure``) and the
    run's algorithm seed; ``started``: when the setup began (the run's wall time counts it)."""

    plant: Plant | None
    failure: PlantFault | None
    alg_seed: np.random.SeedSequence
    started: float


def _bring_up(plan: RunPlan, run_id: int, session_seed: int) -> Setup:
    """The plant of run ``run_id``, before anything of the run is written (see the module
    docstring): an outcome of the start grasp is returned, any other failure raised -- a
    ``PlantFault`` as a ``SetupError``, a ``UserError``, a signal or a bug as they are."""
    started = time.perf_counter()
    plant_seed, alg_seed = np.random.SeedSequence([plan.seed, run_id]).spawn(2)
    try:
        plant = registry.make_plant(plan.cfg.backend, plan.cfg.plant, plan.obj.spec, plant_seed, session_seed)
    except PlantFault as exc:
        if RunStatus(exc.status) == RunStatus.FAULT:
            raise SetupError(f"{exc} (the setup failed before any action; no run recorded)") from None
        return Setup(None, exc, alg_seed, started)  # e.g. the start grasp did not hold
    return Setup(plant, None, alg_seed, started)


# the actions whose observation is flushed only once their dataset point is in the journal
HELD = (Phase.EXPLORE, Phase.ADAPT)


class _Tee:
    """Records to the log and to the progress display. The observation after an exploratory or
    adapting action is flushed only once its dataset point is in the journal."""

    def __init__(self, log: McapLog, progress: Progress):
        self.log, self.progress = log, progress
        self._point_follows = False

    def __call__(self, rec: Record) -> None:
        if isinstance(rec, ControlRecord):
            self._point_follows = rec.phase in HELD
        hold = isinstance(rec, ObservationRecord) and self._point_follows
        with writing(self.log.path):
            self.log(rec, flush=not hold)
        self.progress(rec)


class CommandRun:
    """The run of one plan on an open, locked session (see the module docstring)."""

    def __init__(self, session: Session, plan: RunPlan, progress: Progress, setup: Setup,
                 dataset: Dataset | None, model: ManipulationModel | None, recovered: list[Point] | None = None,
                 live: Mirror | None = None):
        self.session, self.plan, self.progress, self.live = session, plan, progress, live
        self.dataset, self.model = dataset, model
        self.recovered = recovered or []
        self.runner: Runner | None = None
        self.plant: Plant | None = setup.plant  # this run's from now on: closed whatever happens
        self.alg_seed = setup.alg_seed
        self.journal: JournalWriter | None = None
        self.setup_failure: PlantFault | None = setup.failure
        self.outcome: Outcome | None = None
        self.log: McapLog | None = None
        self.signal: int | None = None
        self.grasp_held: bool | None = None
        self.t_start = setup.started

    def __enter__(self) -> CommandRun:
        plan = self.plan
        info = dataclasses.replace(plan.info, session=str(self.session.path))
        try:
            self.run = self.session.begin_run(plan.command, info.to_dict())
        except BaseException:
            self._close_plant()
            raise
        info = dataclasses.replace(info, run=self.run["name"])
        self.log_path = self.session.log_path(self.run)
        try:
            with writing(self.log_path, "cannot start the log"):
                self.log = McapLog(self.log_path, mirror=self.live)
                self.log.run_info(plan.command, plan.cfg.algorithm.variant, plan.seed,
                                  {**info.to_dict(), "config": configmod.snapshot(plan.cfg)})
            self.journal = self.session.journal(self.run) if plan.join else None
            if self.recovered:
                runs = sorted({p.run for p in self.recovered})
                self._log_event(EventKind.DATASET_RECOVERED, f"{len(self.recovered)} dataset points of run(s) "
                                f"{', '.join(map(str, runs))} recovered from the journal", points=len(self.recovered),
                                runs=runs)
            if self.setup_failure is not None:  # e.g. the start grasp did not hold
                status, _ = settle_status(None, self.setup_failure)
                self._log_event(EventKind.TRACE_FAILED, f"{status}: {self.setup_failure}", status=status)
                return self
            assert self.plant is not None  # set up, or the setup's failure is known
            self.runner = Runner(self.plant, plan.cfg.algorithm, np.random.default_rng(self.alg_seed),
                                 _Tee(self.log, self.progress), dataset=self.dataset, model=self.model)
            self.runner.dataset.listener = self._record_point
        except BaseException as exc:
            if self.__exit__(type(exc), exc, None):  # stopped by a signal before it began: recorded
                self.runner = None
                return self
            raise
        return self

    def _log_event(self, kind: EventKind, message: str, **data: Any) -> None:
        if self.log is not None:
            with writing(self.log.path):
                self.log(EventRecord(0 if self.runner is None else self.runner.state.t, kind, message, data))

    def _record_point(self, u: np.ndarray, dz: np.ndarray, phase: str) -> None:
        """A new dataset point: into the journal, then the log's record of its action to disk --
        held for it (``HELD``); an MPC step's observation was flushed when it was recorded, so
        its point (online learning) needs no flush of its own."""
        if self.journal is not None:
            self.journal(u, dz, phase)
        if self.log is not None and phase in HELD:
            with writing(self.log.path):
                self.log.flush()

    def body(self) -> None:
        """What the plan asks of the runner: explore (a new grasp's actions, then fit on all), or
        trace, exploring first when there is no model and refitting when the dataset holds
        points the model was not fitted on (recovered from a run that never saved)."""
        r, plan = self.runner, self.plan
        if r is None:  # the plant could not be built: nothing to run
            return
        if plan.trajectory is None:
            r.explore(plan.explore) if plan.explore > 0 else r.fit()
            return
        if r.model is None and not (plan.explore == 0 and len(r.dataset) >= 2):
            r.explore(plan.explore)
        elif r.model is None or self.recovered:  # no model yet, or points it was not fitted on
            r.fit()
        if not plan.trajectory.relative:  # its start is known now: the reach guard as for a relative one
            if r.state.z is None:
                r.start()
            guard_reach(plan.trajectory, plan.obj, plan.force, r.state.z_start)
        r.trace(plan.trajectory)

    def __exit__(self, exc_type: Any, exc: BaseException | None, tb: Any) -> bool:
        if self.outcome is not None:  # closed already (on the way out of __enter__)
            return False
        r = self.runner
        status, reason = settle_status(r.state.status if r is not None else None, exc or self.setup_failure)
        self.signal = signals.signum_of(exc) if exc is not None else None
        try:
            with signals.deferred():
                if r is not None:
                    if exc is not None and not isinstance(exc, PlantFault):
                        r.state.status, r.state.reason = status, reason
                        if status == RunStatus.INTERRUPTED:
                            r.event(EventKind.INTERRUPTED, f"stopped: {reason}")
                        else:
                            r.event(EventKind.TRACE_FAILED, f"{status}: {reason}", status=status)
                elif exc is not None:
                    kind = EventKind.INTERRUPTED if status == RunStatus.INTERRUPTED else EventKind.TRACE_FAILED
                    self._log_event(kind, f"setup: {reason}", status=status)
        except StorageError:
            pass  # the log cannot take it; the manifest still records the run below
        finally:
            self._close(status, reason)
        # a plant's fault and a signal are outcomes of the run; anything else goes on up
        return isinstance(exc, PlantFault) or self.signal is not None

    def _close(self, status: RunStatus, reason: str) -> None:
        with signals.deferred():  # a signal now waits until everything is saved
            problems = self._save()
            if problems:
                status, reason = RunStatus.FAILED, f"not saved: {problems[0]}"
            r = self.runner
            metrics = r.state.summary() if r is not None else {"status": status, "reason": reason}
            metrics["status"] = status
            metrics["reason"] = reason if problems or not metrics.get("reason") else metrics["reason"]
            if r is not None:
                metrics["dataset_points"] = len(r.dataset)
                metrics["model_sha256"] = self.session.model_sha256()
                metrics["grasp_held"] = self.grasp_held
            metrics["wall_time_s"] = time.perf_counter() - self.t_start
            metrics["joined"] = self.plan.join
            if self.log is not None:
                try:
                    with writing(self.log.path, "cannot finish the log"):
                        self.log.summary(metrics)
                        self.log.close()
                except StorageError as exc:
                    problems.append(str(exc))
            recorded = "the run is recorded as failed"
            try:
                self.session.end_run(self.run, status, metrics)
            except StorageError as exc:
                problems.append(str(exc))
                recorded = "the run could not be recorded: it stays 'running' in the manifest and reads as 'crashed'"
            self.outcome = Outcome(self.session.path, self.run, status, metrics, self.log_path, self.signal)
        self.outcome.late_signal = signals.take()
        if problems:
            more = f" (and {len(problems) - 1} more failed writes)" if len(problems) > 1 else ""
            raise StorageError(f"{problems[0]}{more}; {recorded}")

    def _close_plant(self) -> list[str]:
        problems = []
        try:
            if self.plant is not None:
                try:  # how the run leaves the object: still held? (a GraspWeak stop must)
                    self.grasp_held = bool(self.plant.status().grasp_held)
                except Exception:
                    self.grasp_held = None
                self.plant.close()
        except Exception as exc:  # closing must go on to the saving
            problems.append(f"closing the plant failed: {exc}")
        return problems

    def _save(self) -> list[str]:
        """Close the plant and the journal, save D and the models; what failed, in one line each."""
        problems = self._close_plant()
        if self.journal is not None:
            try:
                self.journal.close()
            except StorageError as exc:
                problems.append(str(exc))
        r = self.runner
        if r is not None and self.plan.join:
            try:
                self.session.save_model(r.dataset, r.model, self.journal.lines if self.journal is not None else None)
            except StorageError as exc:
                problems.append(str(exc))
        return problems


def _open_session(plan: RunPlan) -> Session:
    if plan.create is not None:
        return Session.create(plan.session_dir, plan.create, configmod.snapshot(plan.cfg), plan.info.provenance())
    return Session.open(plan.session_dir)


def _starting_point(session: Session, plan: RunPlan) -> tuple[Dataset | None, ManipulationModel | None, list[Point]]:
    """What the run starts from, read under the lock: (dataset, model, the recovered points)."""
    if plan.start_from is not None:
        dataset, model = plan.start_from
        if plan.create is not None and dataset is not None:
            session.save_model(dataset, model, journal_lines=0)  # the new session starts as a copy of the source
        return dataset, model, []
    if plan.create is not None:
        return None, None, []
    session.check_compatible(plan.cfg.backend, plan.cfg.controls(),
                             plan.cfg.algorithm.model.pom_dims, plan.any_backend)
    recovered = session.unsaved_points()
    dataset, model = session.load_dataset(), session.load_model()
    if model is None and plan.explore < 2 and (dataset is None or len(dataset) < 2):
        raise UserError(f"{session.path}: the session has no model; explore first or pass --initial N (N >= 2)")
    return dataset, model, recovered


def _info(session: Session, plan: RunPlan, dataset: Dataset | None, model: ManipulationModel | None) -> RunInfo:
    """The plan's RunInfo with what only the session knows: the model the run starts with."""
    info = plan.info
    if plan.start_from is None and plan.create is not None:
        return dataclasses.replace(info, model_from=None, model_initial=plan.explore)
    points = len(dataset) if dataset is not None else 0
    explored = dataset.phase.count(Phase.EXPLORE) if dataset is not None else 0
    described = jsonable(model.describe()) if model is not None else None
    sha = session.model_sha256() if plan.start_from is None else info.source_model_sha256
    if plan.trajectory is not None and model is not None and plan.start_from is None:  # traced with the session's model
        info = dataclasses.replace(info, initial=0, d=None, a=None)
    elif plan.start_from is None:
        info = dataclasses.replace(info, model_from=None)
    initial = explored if plan.trajectory is not None and model is not None else explored + info.initial
    return dataclasses.replace(info, model_points=points, model_initial=initial, model_sha256=sha, model=described)


def execute(plan: RunPlan, progress: Progress = no_progress, live: Mirror | None = None) -> Outcome:
    """Run a plan: lock its session, load, set up the plant, run, save (see the module docstring;
    a new session is created once its plant is up). ``live``: a mirror of the run's log (a
    selfid_cli.logs.live.LiveStream), or None."""
    setup = _bring_up(plan, 1, int(plan.create.get("seed", 0))) if plan.create is not None else None
    session: Session | None = None
    try:
        with folder_syncs_deferred():  # the session's renames durable at the end, once (and at its ordering points)
            made = plan.create is not None and not plan.session_dir.exists()
            session = _open_session(plan)
            with session.lock():
                dataset, model, recovered = _starting_point(session, plan)
                if setup is None:
                    setup = _bring_up(plan, session.next_run_id(), int(session.setup.get("seed", 0)))
                info = _info(session, plan, dataset, model)
                run = CommandRun(session, dataclasses.replace(plan, info=info), progress, setup, dataset, model,
                                 recovered, live)
                setup = None  # the run's now: it closes the plant
                with run:
                    run.body()
    except StorageError:  # e.g. a full disk before the run was recorded: no half-made session is left
        if plan.create is not None and session is not None:
            session.remove_new(made)
        raise
    finally:
        if setup is not None and setup.plant is not None:  # set up, but the run never began
            setup.plant.close()
    assert run.outcome is not None
    return run.outcome
