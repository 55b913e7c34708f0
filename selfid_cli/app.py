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
from selfid_cli.core.loop import AlgorithmParams, Runner, split_initial
from selfid_cli.core.records import EventRecord, Record
from selfid_cli.core.trajectory import Trajectory
from selfid_cli.errors import UserError
from selfid_cli.mcaplog import McapLog
from selfid_cli.plants.base import PlantFault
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


def _check_object(cfg: configmod.RunConfig, name: str) -> str:
    """Validate the object file now (before anything is written); return its name."""
    if cfg.backend == "sim":
        from selfid_cli.plants.sim.objects import load_object
        return load_object(name).name
    return name


def _setup(cfg: configmod.RunConfig, obj_name: str) -> dict:
    return {"backend": cfg.backend, "control_dim": 2, "pom_dims": cfg.algorithm.model.pom_dims,
            "object": obj_name, "variant": cfg.variant}


class _Sink:
    """Tee records to the log and to the progress display."""

    def __init__(self, log: McapLog, progress: Progress):
        self.log = log
        self.progress = progress

    def __call__(self, rec: Record) -> None:
        self.log(rec)
        self.progress(rec)


def _run(session: Session, cfg: configmod.RunConfig, command: str, obj_name: str, seed: int,
         info: dict, body: Callable[[Runner], None], progress: Progress,
         dataset=None, model=None) -> Outcome:
    run = session.begin_run(command, {**info, "object": obj_name, "seed": seed, "variant": cfg.algorithm.variant,
                                      "backend": cfg.backend})
    log_path = session.log_path(run)
    log = McapLog(log_path)
    plant_seed, alg_seed = np.random.SeedSequence([seed, run["id"]]).spawn(2)
    runner = None
    status = "failed"
    setup_error = ""
    t_start = time.perf_counter()
    try:
        log.run_info(command, cfg.algorithm.variant, seed, {**info, "object": obj_name, "backend": cfg.backend,
                                                   "session": str(session.path), "run": run["name"],
                                                   "config": configmod.snapshot(cfg)})
        sink = _Sink(log, progress)
        try:
            plant = make_plant(cfg, obj_name, plant_seed)
        except UserError as exc:  # the hardware is not set up as configured: record why, then report
            status = "failed"
            log(EventRecord(0, "trace_failed", f"setup: {exc}", {"status": "failed"}))
            setup_error = str(exc)
            raise
        except PlantFault as exc:
            log(EventRecord(0, "trace_failed", f"grasp_lost: {exc}", {"status": "grasp_lost"}))
            metrics = {"status": "grasp_lost", "reason": str(exc)}
            status = "grasp_lost"
            log.summary(metrics)
            session.end_run(run, status, metrics)
            return Outcome(session.path, run, status, metrics, log_path)
        with plant:
            runner = Runner(plant, cfg.algorithm, np.random.default_rng(alg_seed), sink,
                            dataset=dataset, model=model)
            try:
                body(runner)
                status = runner.state.status if runner.state.status != "running" else "finished"
            except PlantFault:
                status = runner.state.status if runner.state.status != "running" else "fault"
            except KeyboardInterrupt:
                runner.state.status = "interrupted"
                runner.state.reason = "interrupted by the user (Ctrl-C)"
                runner.event("interrupted", "stopped by the user (Ctrl-C)")
                status = "interrupted"
    finally:
        metrics = runner.state.summary() if runner is not None else {"status": status}
        metrics["status"] = status
        if runner is None and setup_error:
            metrics["reason"] = setup_error
        metrics["wall_time_s"] = time.perf_counter() - t_start
        if runner is not None:
            metrics["dataset_points"] = len(runner.dataset)
            session.save_model(runner.dataset, runner.model)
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
    existing = Session.open(session_dir) if Session.exists(session_dir) else None
    cfg = resolve_config(config_path, variant, backend, existing)
    obj_name = _check_object(cfg, obj or (existing.setup["object"] if existing else "orange_cube"))
    if existing is not None:
        existing.check_compatible(cfg.backend, 2, cfg.algorithm.model.pom_dims)
        dataset, session = existing.load_dataset(), existing
    else:
        dataset = None
        session = Session.create(session_dir, _setup(cfg, obj_name), configmod.snapshot(cfg))
    d, a = split_initial(initial, cfg.algorithm.exploration.density_fraction)

    def body(r: Runner) -> None:
        r.explore(initial)
        r.state.status = "finished"

    return _run(session, cfg, "explore", obj_name, seed, {"initial": initial, "d": d, "a": a},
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
    if Session.exists(session_dir):
        session = Session.open(session_dir)
        cfg = resolve_config(config_path, variant, backend, session)
        obj_name = _check_object(cfg, obj or session.setup["object"])
        session.check_compatible(cfg.backend, 2, cfg.algorithm.model.pom_dims, any_backend)
        dataset, model = session.load_dataset(), session.load_model()
    else:
        if not create:
            raise UserError(f"{session_dir}: no such session; explore first (selfid explore --session {session_dir}) "
                            "or pass --create to explore and trace in one run")
        if Path(session_dir).exists() and any(Path(session_dir).iterdir()):
            raise UserError(f"{session_dir}: folder is not empty and not a session")
        cfg = resolve_config(config_path, variant, backend, None)
        obj_name = _check_object(cfg, obj or "orange_cube")
        if initial < 2:
            raise UserError(f"--initial {initial} is too few to explore a new session (at least 2)")
        session = Session.create(session_dir, _setup(cfg, obj_name), configmod.snapshot(cfg))
        dataset, model = None, None
    if model is None and initial < 2 and (dataset is None or len(dataset) < 2):
        raise UserError(f"{session_dir}: the session has no model; explore first or pass --initial N (N >= 2)")
    info = {"trajectory": traj.name, "trajectory_file": str(trajectory),
            "initial": initial if model is None else 0, "model_from": str(session.path) if model is not None else None}
    return _run(session, cfg, "trace", obj_name, seed, info, _trace_body(traj, initial), progress,
                dataset=dataset, model=model)


def transfer(source_dir: str, session_dir: str, obj: str, trajectory: str, config_path: str | None = None,
             variant: str | None = None, seed: int = 0, any_backend: bool = False,
             progress: Progress = _no_progress) -> Outcome:
    """Start a new session on ``obj`` from the dataset and models of ``source_dir`` (Sec. IV-C),
    with no initial exploratory actions, and trace."""
    traj = load_trajectory(trajectory)
    source = Session.open(source_dir)
    cfg = resolve_config(config_path, variant, None, source)
    obj_name = _check_object(cfg, obj)
    source.check_compatible(cfg.backend, 2, cfg.algorithm.model.pom_dims, any_backend)
    dataset, model = source.load_dataset(), source.load_model()
    if model is None:
        raise UserError(f"{source_dir}: the source session has no model to transfer (explore there first)")
    if Path(session_dir).resolve() == Path(source_dir).resolve():
        raise UserError("--session must be a new folder, not the source session")
    provenance = {"transferred_from": str(Path(source_dir).resolve()), "source_object": source.setup.get("object"),
                  "source_points": len(dataset) if dataset is not None else 0,
                  "source_model_sha256": source.manifest["artifacts"].get("model.joblib", {}).get("sha256")}
    session = Session.create(session_dir, _setup(cfg, obj_name), configmod.snapshot(cfg), provenance)
    session.save_model(dataset, model)
    info = {"trajectory": traj.name, "trajectory_file": str(trajectory), "initial": 0,
            "transferred_from": provenance["transferred_from"], "source_object": provenance["source_object"],
            "source_points": provenance["source_points"]}
    return _run(session, cfg, "transfer", obj_name, seed, info, _trace_body(traj, 0), progress,
                dataset=dataset, model=model)


__all__ = ["explore", "trace", "transfer", "Outcome", "AlgorithmParams"]
