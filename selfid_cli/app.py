"""What the commands do, between the CLI (parsing, printing) and the core (algorithms).

Every command run follows the same steps: check all inputs first (config, object, trajectory,
session) so a mistake changes nothing; open the session and register the run; open its MCAP log
and the plant; run the core ``Runner``; then, whatever happened (finished, failed, Ctrl-C), save
the dataset and models, write the summary, finish the log and close the plant.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Callable

import numpy as np

from selfid_cli import config as configmod
from selfid_cli.core.loop import Runner, split_initial
from selfid_cli.core.records import EventRecord, Record
from selfid_cli.core.trajectory import Trajectory
from selfid_cli.errors import UserError
from selfid_cli.mcaplog import McapLog
from selfid_cli.plants.base import GraspLost, PlantFault
from selfid_cli.plants.factory import make_plant
from selfid_cli.session import Session
from selfid_cli.trajectory_file import load_trajectory
from selfid_cli.typedyaml import YamlDoc, build

Progress = Callable[[Record], None]


def _no_progress(rec: Record) -> None:
    pass


@dataclasses.dataclass
class Outcome:
    """The result of one command run."""

    session: Path
    run: dict
    status: str
    metrics: dict
    log: Path


def _config_from_session(session: Session) -> configmod.RunConfig:
    snap = session.manifest.get("config")
    doc = YamlDoc(str(session.path / "manifest.json"), snap, {})
    return build(configmod.RunConfig, doc, snap)


def resolve_config(config_path: "str | configmod.RunConfig | None", variant: str | None, backend: str | None,
                   session: Session | None = None) -> configmod.RunConfig:
    """The session's own configuration, unless the user gives a file (or a RunConfig) or a variant."""
    if isinstance(config_path, configmod.RunConfig):
        return dataclasses.replace(config_path, backend=backend) if backend else config_path
    if session is not None and config_path is None and variant is None:
        cfg = _config_from_session(session)
        return dataclasses.replace(cfg, backend=backend) if backend else cfg
    return configmod.load_run_config(config_path, variant, backend)


@dataclasses.dataclass(frozen=True)
class ObjectRef:
    """An object as the user named it: ``spec`` is what to load (a shipped name or a path),
    ``name`` the object's own name, for summaries and logs."""

    spec: str
    name: str


def _check_object(cfg: configmod.RunConfig, spec: str) -> ObjectRef:
    """Validate the object file now (before anything is written)."""
    if cfg.backend == "sim":
        from selfid_cli.plants.sim.objects import load_object
        return ObjectRef(spec, load_object(spec).name)
    return ObjectRef(spec, spec)


def _session_object(session: Session, cfg: configmod.RunConfig, given: str | None) -> ObjectRef:
    """The session's object; a different one is refused (model transfer is its own command)."""
    setup = session.setup
    own = ObjectRef(setup.get("object_spec", setup["object"]), setup["object"])
    if given is None:
        return _check_object(cfg, own.spec)
    ref = _check_object(cfg, given)
    if ref.name != own.name:
        raise UserError(f"{session.path}: this session's object is {own.name!r}, not {ref.name!r}; to use its model "
                        f"on another object start a new session with `selfid transfer --from {session.path}`")
    return ref


def _check_seed(seed: int) -> None:
    if seed < 0:
        raise UserError(f"--seed must be >= 0, got {seed}")


def _setup(cfg: configmod.RunConfig, obj: ObjectRef) -> dict:
    return {"backend": cfg.backend, "control_dim": 2, "pom_dims": cfg.algorithm.model.pom_dims,
            "object": obj.name, "object_spec": obj.spec, "variant": cfg.variant}


class _Sink:
    """Tee records to the log and to the progress display."""

    def __init__(self, log: McapLog, progress: Progress):
        self.log = log
        self.progress = progress

    def __call__(self, rec: Record) -> None:
        self.log(rec)
        self.progress(rec)


def _run(session: Session, cfg: configmod.RunConfig, command: str, obj: ObjectRef, seed: int,
         info: dict, body: Callable[[Runner], None], progress: Progress,
         dataset=None, model=None) -> Outcome:
    with session.lock():
        return _run_locked(session, cfg, command, obj, seed, info, body, progress, dataset, model)


def _run_locked(session, cfg, command, obj, seed, info, body, progress, dataset, model) -> Outcome:
    run = session.begin_run(command, {**info, "object": obj.name, "seed": seed, "variant": cfg.algorithm.variant,
                                      "backend": cfg.backend})
    log_path = session.log_path(run)
    runner = None
    status, reason = "failed", ""
    t_start = time.perf_counter()
    log = McapLog(log_path)
    try:
        plant_seed, alg_seed = np.random.SeedSequence([seed, run["id"]]).spawn(2)
        log.run_info(command, cfg.algorithm.variant, seed, {**info, "object": obj.name, "object_spec": obj.spec,
                                                             "backend": cfg.backend, "session": str(session.path),
                                                             "run": run["name"], "config": configmod.snapshot(cfg)})
        sink = _Sink(log, progress)
        try:
            plant = make_plant(cfg, obj.spec, plant_seed)
        except PlantFault as exc:  # e.g. the start grasp did not hold
            status = "grasp_lost" if isinstance(exc, GraspLost) else "fault"
            reason = str(exc)
            log(EventRecord(0, "trace_failed", f"{status}: {exc}", {"status": status}))
        else:
            with plant:
                runner = Runner(plant, cfg.algorithm, np.random.default_rng(alg_seed), sink,
                                dataset=dataset, model=model)
                try:
                    body(runner)
                    status = runner.state.status if runner.state.status != "running" else "finished"
                except PlantFault:
                    status = runner.state.status if runner.state.status != "running" else "fault"
    except KeyboardInterrupt:
        status, reason = "interrupted", "interrupted by the user (Ctrl-C)"
        if runner is not None:
            runner.state.status, runner.state.reason = status, reason
            runner.event("interrupted", "stopped by the user (Ctrl-C)")
    except SystemExit as exc:  # SIGTERM / SIGHUP on the hardware backend: clean up, then exit
        status, reason = "interrupted", f"terminated by a signal (exit {exc.code})"
        if runner is not None:
            runner.state.status, runner.state.reason = status, reason
            runner.event("interrupted", reason)
        raise
    except UserError as exc:  # e.g. the hardware is not set up as configured: record why, then report
        reason = str(exc)
        log(EventRecord(0, "trace_failed", f"setup: {exc}", {"status": "failed"}))
        raise
    finally:
        metrics = runner.state.summary() if runner is not None else {"status": status, "reason": reason}
        metrics["status"] = status
        if reason and not metrics.get("reason"):
            metrics["reason"] = reason
        metrics["wall_time_s"] = time.perf_counter() - t_start
        try:
            if runner is not None:
                metrics["dataset_points"] = len(runner.dataset)
                session.save_model(runner.dataset, runner.model)
        finally:
            try:
                log.summary(metrics)
            finally:
                log.close()
                session.end_run(run, status, metrics)
    return Outcome(session.path, run, status, metrics, log_path)


def explore(session_dir: str, obj: str | None, initial: int, config_path: str | None = None,
            variant: str | None = None, backend: str | None = None, seed: int = 0,
            progress: Progress = _no_progress) -> Outcome:
    """Exploratory actions on a new grasp, fit the models; creates or extends a session."""
    if initial < 2:
        raise UserError(f"--initial must be at least 2 (got {initial}): Eq. 4 needs two points")
    _check_seed(seed)
    existing = Session.open(session_dir) if Session.exists(session_dir) else None
    cfg = resolve_config(config_path, variant, backend, existing)
    if existing is not None:
        obj_ref = _session_object(existing, cfg, obj)
        existing.check_compatible(cfg.backend, 2, cfg.algorithm.model.pom_dims)
        dataset, session = existing.load_dataset(), existing
    else:
        obj_ref = _check_object(cfg, obj or "orange_cube")
        dataset = None
        session = Session.create(session_dir, _setup(cfg, obj_ref), configmod.snapshot(cfg))
    d, a = split_initial(initial, cfg.algorithm.exploration.density_fraction)

    def body(r: Runner) -> None:
        r.explore(initial)
        r.state.status = "finished"

    return _run(session, cfg, "explore", obj_ref, seed, {"initial": initial, "d": d, "a": a},
                body, progress, dataset=dataset)


def _trace_body(traj: Trajectory, initial: int) -> Callable[[Runner], None]:
    def body(r: Runner) -> None:
        if r.model is None:
            if len(r.dataset) >= 2 and initial == 0:
                r.fit()
            else:
                r.explore(initial)
        r.trace(traj)
    return body


def trace(trajectory: str, session_dir: str, obj: str | None = None, initial: int = 20,
          config_path: str | None = None, variant: str | None = None, backend: str | None = None,
          seed: int = 0, any_backend: bool = False, progress: Progress = _no_progress,
          create: bool = False) -> Outcome:
    """MPC tracing with the session's model (exploring first if it has none).

    A missing session is an error unless ``create``: then it is created and explored first,
    all in this one run (one log), as the sweep's cells do.
    """
    traj = load_trajectory(trajectory)
    _check_seed(seed)
    if initial < 0:
        raise UserError(f"--initial must be >= 0, got {initial}")
    if Session.exists(session_dir):
        session = Session.open(session_dir)
        cfg = resolve_config(config_path, variant, backend, session)
        obj_ref = _session_object(session, cfg, obj)
        session.check_compatible(cfg.backend, 2, cfg.algorithm.model.pom_dims, any_backend)
        dataset, model = session.load_dataset(), session.load_model()
    else:
        if not create:
            raise UserError(f"{session_dir}: no such session; explore first (selfid explore --session {session_dir}) "
                            "or pass --create to explore and trace in one run")
        if Path(session_dir).exists() and any(Path(session_dir).iterdir()):
            raise UserError(f"{session_dir}: folder is not empty and not a session")
        cfg = resolve_config(config_path, variant, backend, None)
        obj_ref = _check_object(cfg, obj or "orange_cube")
        if initial < 2:
            raise UserError(f"--initial {initial} is too few to explore a new session (at least 2)")
        session = Session.create(session_dir, _setup(cfg, obj_ref), configmod.snapshot(cfg))
        dataset, model = None, None
    if model is None and initial < 2 and (dataset is None or len(dataset) < 2):
        raise UserError(f"{session_dir}: the session has no model; explore first or pass --initial N (N >= 2)")
    info = {"trajectory": traj.name, "trajectory_file": str(trajectory),
            "initial": initial if model is None else 0, "model_from": str(session.path) if model is not None else None}
    return _run(session, cfg, "trace", obj_ref, seed, info, _trace_body(traj, initial), progress,
                dataset=dataset, model=model)


def transfer(source_dir: str, session_dir: str, obj: str, trajectory: str, config_path: str | None = None,
             variant: str | None = None, seed: int = 0, any_backend: bool = False,
             progress: Progress = _no_progress) -> Outcome:
    """Start a new session on ``obj`` from the dataset and models of ``source_dir`` (Sec. IV-C),
    with no initial exploratory actions, and trace."""
    traj = load_trajectory(trajectory)
    _check_seed(seed)
    source = Session.open(source_dir)
    cfg = resolve_config(config_path, variant, None, source)
    obj_ref = _check_object(cfg, obj)
    source.check_compatible(cfg.backend, 2, cfg.algorithm.model.pom_dims, any_backend)
    dataset, model = source.load_dataset(), source.load_model()
    if model is None:
        raise UserError(f"{source_dir}: the source session has no model to transfer (explore there first)")
    if Path(session_dir).resolve() == Path(source_dir).resolve():
        raise UserError("--session must be a new folder, not the source session")
    provenance = {"transferred_from": str(Path(source_dir).resolve()), "source_object": source.setup.get("object"),
                  "source_points": len(dataset) if dataset is not None else 0,
                  "source_model_sha256": source.manifest["artifacts"].get("model.joblib", {}).get("sha256")}
    if Session.exists(session_dir) or (Path(session_dir).exists() and any(Path(session_dir).iterdir())):
        raise UserError(f"{session_dir}: --session must be a new (or empty) folder for the new object")
    session = Session.create(session_dir, _setup(cfg, obj_ref), configmod.snapshot(cfg), provenance)
    session.save_model(dataset, model)
    info = {"trajectory": traj.name, "trajectory_file": str(trajectory), "initial": 0,
            "transferred_from": provenance["transferred_from"], "source_object": provenance["source_object"],
            "source_points": provenance["source_points"]}
    return _run(session, cfg, "transfer", obj_ref, seed, info, _trace_body(traj, 0), progress,
                dataset=dataset, model=model)


__all__ = ["explore", "trace", "transfer", "Outcome"]
