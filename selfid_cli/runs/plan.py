"""What the commands do, between the CLI (parsing, printing) and the core (algorithms).

Each command is two steps, from its request (runs/requests.py: the options, checked when it
is made). ``plan_*`` checks every input -- configuration, object, trajectory,
session, source model -- and returns a ``RunPlan``; a mistake raises ``UserError`` and nothing
has been written. ``lifecycle.execute`` then runs the plan (session, lock, log, plant, runner,
saving; see selfid_cli/runs/lifecycle.py). ``explore``, ``trace`` and ``transfer`` do both.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from selfid_cli.config import run as configmod
from selfid_cli.config.trajectory_file import load_trajectory
from selfid_cli.core.loop import split_initial
from selfid_cli.core.trajectory import Trajectory
from selfid_cli.errors import UserError
from selfid_cli.logs.writer import Mirror
from selfid_cli.plants import registry
from selfid_cli.runs.lifecycle import Outcome, Progress, RunPlan, execute, no_progress
from selfid_cli.runs.reach import guard_reach
from selfid_cli.runs.requests import ConfigArg, ExploreRequest, TraceRequest, TransferRequest
from selfid_cli.runs.runinfo import RunInfo, origin
from selfid_cli.store.durable import versions
from selfid_cli.store.session import MODEL, Session


def resolve_config(config: ConfigArg, variant: str | None, backend: str | None,
                   session: Session | None = None, overrides: Mapping[str, Any] | None = None) -> configmod.RunConfig:
    """The session's own configuration, unless the user gives a file (or a RunConfig) or a
    variant; then ``overrides`` (dotted configuration paths) on top."""
    if isinstance(config, configmod.RunConfig):
        cfg = config.with_backend(backend)
    elif session is not None and config is None and variant is None:
        cfg = configmod.from_snapshot(session.manifest.get("config"), str(session.path / "manifest.json")) \
            .with_backend(backend)
    else:
        cfg = configmod.load_run_config(config, variant, backend)
    return configmod.apply_paths(cfg, dict(overrides or {}), "the request's overrides")


def _check_object(cfg: configmod.RunConfig, spec: str | None) -> registry.ObjectRef:
    """Validate the object now (before anything is written)."""
    backend = registry.get(cfg.backend)
    return backend.check_object(cfg.plant, spec if spec is not None else backend.default_object)


def _session_object(session: Session, cfg: configmod.RunConfig, given: str | None) -> registry.ObjectRef:
    """The session's object; a different one is refused (model transfer is its own command)."""
    setup = session.setup
    own = registry.ObjectRef(setup.get("object_spec", setup["object"]), setup["object"])
    if given is None:
        return _check_object(cfg, own.spec)
    ref = _check_object(cfg, given)
    if ref.name != own.name:
        raise UserError(f"{session.path}: this session's object is {own.name!r}, not {ref.name!r}; to use its model "
                        f"on another object start a new session with `selfid transfer --from {session.path}`")
    return ref


MAX_WAYPOINTS = 100_000  # per segment: more is a mistake in waypoint_spacing, not a finer reference


def check_trajectory(traj: Trajectory, cfg: configmod.RunConfig, ref: registry.ObjectRef, force: bool) -> None:
    """Before anything moves: the waypoints fit in memory, and the path stays in the object's
    known reachable region (unless ``force``: the grasp-margin stop is then what guards it); an
    absolute trajectory is checked once its start is observed (lifecycle.CommandRun.body)."""
    spacing = cfg.algorithm.loop.waypoint_spacing
    longest = traj.max_segment()
    if longest / spacing > MAX_WAYPOINTS:
        raise UserError(f"algorithm.loop.waypoint_spacing: {spacing:g} mm would cut the {longest:.1f} mm segment of "
                        f"{traj.name!r} into {longest / spacing:.3g} waypoints (at most {MAX_WAYPOINTS}); choose a "
                        f"spacing of at least {longest / MAX_WAYPOINTS:.2g} mm")
    guard_reach(traj, ref, force)


def _profile(cfg: configmod.RunConfig) -> str | None:
    """The plant profile a configuration runs (the simulator's ideal or hardware; None: the backend has none)."""
    profile = getattr(cfg.plant, "profile", None)
    return profile if isinstance(profile, str) else None


def _setup(cfg: configmod.RunConfig, obj: registry.ObjectRef, seed: int) -> dict:
    """What a session is: backend, plant profile, dimensions, object, variant, and its seed (what
    stays put between its runs, e.g. a simulated camera's mounting, is drawn from it)."""
    return {"backend": cfg.backend, "profile": _profile(cfg), "control_dim": cfg.controls(),
            "pom_dims": cfg.algorithm.model.pom_dims, "object": obj.name, "object_spec": obj.spec,
            "variant": cfg.variant, "seed": seed}


def _joins(session: Session, cfg: configmod.RunConfig, apart: bool) -> bool:
    """Whether the run's points join the session's dataset: not with ``apart``; a run on another
    plant profile than the session's is refused without it (its points would change the model
    every later run uses), one on another backend (--any-backend) never joins."""
    setup = session.setup
    own = setup["profile"] if "profile" in setup else (session.manifest["config"].get("plant") or {}).get("profile")
    if own != _profile(cfg) and not apart:
        raise UserError(f"{session.path}: explored on the {own!r} profile of {setup['backend']}, this run's "
                        f"configuration is {_profile(cfg)!r}: its points would join the session's dataset and change "
                        "its model for every later run; pass --apart to run without adding them (or start a new session)")
    return not apart and cfg.backend == setup["backend"]


def _info(command: str, cfg: configmod.RunConfig, obj: registry.ObjectRef, seed: int, **kw: Any) -> RunInfo:
    lp = cfg.algorithm.loop
    return RunInfo(command=command, variant=cfg.algorithm.variant, seed=seed, backend=cfg.backend, object=obj.name,
                   object_spec=obj.spec, sigma=cfg.algorithm.mpc.sigma, controller=cfg.algorithm.controller.kind,
                   alpha=lp.alpha, gamma=lp.gamma, waypoint_spacing=lp.waypoint_spacing, object_params=obj.params,
                   versions=versions(), origin=origin(), **kw)


def _with_controller(cfg: configmod.RunConfig, controller: str | None) -> configmod.RunConfig:
    """``cfg`` with the controller the command line asks for (None: the configuration's)."""
    if controller is None:
        return cfg
    alg = cfg.algorithm
    return dataclasses.replace(cfg, algorithm=dataclasses.replace(
        alg, controller=dataclasses.replace(alg.controller, kind=controller)))


def _trajectory(spec: str, cfg: configmod.RunConfig, mode: str | None, scale: float) -> Trajectory:
    """The trajectory file read with the configuration's reachable box (waypoints are checked)."""
    return load_trajectory(spec, scale=scale, mode=mode, box=cfg.algorithm.waypoints.box_mm)


def _new_folder(session_dir: str, what: str) -> None:
    p = Path(session_dir)
    if p.exists() and (not p.is_dir() or any(p.iterdir())):
        raise UserError(f"{session_dir}: {what} must be a new (or empty) folder")


def plan_explore(req: ExploreRequest) -> RunPlan:
    """N exploratory actions on a new grasp, then fit; creates the session or extends its dataset."""
    existing = Session.open(req.session) if Session.exists(req.session) else None
    cfg = resolve_config(req.config, req.variant, req.backend, existing, req.overrides)
    d, a = split_initial(req.initial, cfg.algorithm.exploration.density_fraction)
    if existing is not None:
        ref = _session_object(existing, cfg, req.object)
        existing.check_compatible(cfg.backend, cfg.controls(), cfg.algorithm.model.pom_dims)
        join = _joins(existing, cfg, req.apart)
        create = None
    else:
        _new_folder(req.session, "a new session")
        ref = _check_object(cfg, req.object)
        create, join = _setup(cfg, ref, req.seed), True
    info = _info("explore", cfg, ref, req.seed, initial=req.initial, d=d, a=a, condition=req.condition,
                 axes=dict(req.overrides))
    return RunPlan("explore", Path(req.session), cfg, ref, req.seed, info, explore=req.initial, create=create,
                   join=join)


def plan_trace(req: TraceRequest) -> RunPlan:
    """MPC tracing with the session's model (exploring first if it has none).

    A missing session is an error unless ``req.create``: then it is created and explored first,
    all in this one run (one log), as the sweep's cells do. ``req.mode`` (path or waypoints)
    overrides the trajectory file's; ``req.scale`` multiplies its keypoints.
    """
    if Session.exists(req.session):
        session = Session.open(req.session)
        cfg = _with_controller(resolve_config(req.config, req.variant, req.backend, session, req.overrides),
                               req.controller)
        ref = _session_object(session, cfg, req.object)
        session.check_compatible(cfg.backend, cfg.controls(), cfg.algorithm.model.pom_dims,
                                 req.any_backend)
        join = _joins(session, cfg, req.apart)
        setup = None
        model_from: str | None = str(session.path)
    else:
        if not req.create:
            raise UserError(f"{req.session}: no such session; explore first (selfid explore --session {req.session}) "
                            "or pass --create to explore and trace in one run")
        _new_folder(req.session, "with --create, --session")
        cfg = _with_controller(resolve_config(req.config, req.variant, req.backend, None, req.overrides),
                               req.controller)
        ref = _check_object(cfg, req.object)
        setup, join = _setup(cfg, ref, req.seed), True
        model_from = None
    traj = _trajectory(req.trajectory, cfg, req.mode, req.scale)
    check_trajectory(traj, cfg, ref, req.force)
    info = _info("trace", cfg, ref, req.seed, initial=req.initial, trajectory=traj.name,
                 trajectory_file=str(req.trajectory), model_from=model_from, condition=req.condition, mode=traj.mode,
                 scale=req.scale, axes=dict(req.overrides))
    return RunPlan("trace", Path(req.session), cfg, ref, req.seed, info, explore=req.initial, trajectory=traj,
                   create=setup, any_backend=req.any_backend, join=join, force=req.force)


def plan_transfer(req: TransferRequest) -> RunPlan:
    """A new session on ``req.object`` starting from the dataset and models of ``req.source``
    (Sec. IV-C), with no initial exploratory actions, then a trace."""
    source = Session.open(req.source)
    cfg = _with_controller(resolve_config(req.config, req.variant, req.backend, source, req.overrides), req.controller)
    traj = _trajectory(req.trajectory, cfg, req.mode, req.scale)
    ref = _check_object(cfg, req.object)
    source.check_compatible(cfg.backend, cfg.controls(), cfg.algorithm.model.pom_dims,
                            req.any_backend)
    if Path(req.session).resolve() == Path(req.source).resolve():
        raise UserError("--session must be a new folder, not the source session")
    if Session.exists(req.session):
        raise UserError(f"{req.session}: --session must be a new (or empty) folder for the new object")
    _new_folder(req.session, "--session (the new object's)")
    check_trajectory(traj, cfg, ref, req.force)
    dataset, model = source.load_dataset(), source.load_model()
    if model is None:
        raise UserError(f"{req.source}: the source session has no model to transfer (explore there first)")
    sha = source.manifest["artifacts"].get(MODEL, {}).get("sha256")
    points = len(dataset) if dataset is not None else 0
    info = _info("transfer", cfg, ref, req.seed, initial=0, trajectory=traj.name, trajectory_file=str(req.trajectory),
                 model_points=points, transferred_from=str(Path(req.source).resolve()),
                 source_object=source.setup.get("object"), source_points=points, source_model_sha256=sha,
                 condition=req.condition, mode=traj.mode, scale=req.scale, axes=dict(req.overrides))
    return RunPlan("transfer", Path(req.session), cfg, ref, req.seed, info, trajectory=traj,
                   create=_setup(cfg, ref, req.seed), start_from=(dataset, model), force=req.force)


def plan(req: ExploreRequest | TraceRequest | TransferRequest) -> RunPlan:
    """The plan of any request."""
    if isinstance(req, ExploreRequest):
        return plan_explore(req)
    if isinstance(req, TraceRequest):
        return plan_trace(req)
    return plan_transfer(req)


def run(req: ExploreRequest | TraceRequest | TransferRequest, progress: Progress = no_progress,
        live: Mirror | None = None) -> Outcome:
    """Plan and execute a request: what `selfid explore`, `trace` and `transfer` do."""
    return execute(plan(req), progress, live)


def explore(session: str, progress: Progress = no_progress, live: Mirror | None = None, **options: Any) -> Outcome:
    """`selfid explore` from a script: ``explore("sessions/a", object="apple", initial=20)``
    (the options are ExploreRequest's fields)."""
    return run(ExploreRequest(session=session, **options), progress, live)


def trace(trajectory: str, session: str, progress: Progress = no_progress, live: Mirror | None = None,
          **options: Any) -> Outcome:
    """`selfid trace` from a script: ``trace("square", "sessions/a")`` (options: TraceRequest's fields)."""
    return run(TraceRequest(trajectory=trajectory, session=session, **options), progress, live)


def transfer(trajectory: str, source: str, session: str, object: str, progress: Progress = no_progress,
             live: Mirror | None = None, **options: Any) -> Outcome:
    """`selfid transfer` from a script (options: TransferRequest's fields)."""
    return run(TransferRequest(source=source, session=session, object=object, trajectory=trajectory, **options),
               progress, live)


__all__ = ["explore", "trace", "transfer", "run", "plan", "plan_explore", "plan_trace", "plan_transfer", "Outcome",
           "ExploreRequest", "TraceRequest", "TransferRequest"]
