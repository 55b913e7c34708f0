"""What the commands do, between the CLI (parsing, printing) and the core (algorithms).

Each command is two steps. ``plan_*`` checks every input -- configuration, object, trajectory,
session, source model -- and returns a ``RunPlan``; a mistake raises ``UserError`` and nothing
has been written. ``lifecycle.execute`` then runs the plan (session, lock, log, plant, runner,
saving; see selfid_cli/runs/lifecycle.py). ``explore``, ``trace`` and ``transfer`` do both.
"""

from __future__ import annotations

import dataclasses
import typing
from pathlib import Path
from typing import Any

import numpy as np

from selfid_cli.config import run as configmod
from selfid_cli.config.trajectory_file import check_scale, load_trajectory
from selfid_cli.core.controllers import CONTROLLER_KINDS, ControllerKind
from selfid_cli.core.loop import split_initial
from selfid_cli.core.trajectory import Trajectory, first_outside
from selfid_cli.errors import UserError
from selfid_cli.logs.writer import Mirror
from selfid_cli.plants import registry
from selfid_cli.runs.lifecycle import Outcome, Progress, RunPlan, execute, no_progress
from selfid_cli.runs.runinfo import RunInfo
from selfid_cli.store.durable import versions
from selfid_cli.store.session import Session

ConfigArg = str | configmod.RunConfig | None  # a config file, a built configuration, or neither


def resolve_config(config: ConfigArg, variant: str | None, backend: str | None,
                   session: Session | None = None) -> configmod.RunConfig:
    """The session's own configuration, unless the user gives a file (or a RunConfig) or a variant."""
    if isinstance(config, configmod.RunConfig):
        return config.with_backend(backend)
    if session is not None and config is None and variant is None:
        return configmod.from_snapshot(session.manifest.get("config"), str(session.path / "manifest.json")) \
            .with_backend(backend)
    return configmod.load_run_config(config, variant, backend)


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
    known reachable region (unless ``force``: the grasp-margin stop is then what guards it)."""
    spacing = cfg.algorithm.loop.waypoint_spacing
    longest = traj.max_segment()
    if longest / spacing > MAX_WAYPOINTS:
        raise UserError(f"algorithm.loop.waypoint_spacing: {spacing:g} mm would cut the {longest:.1f} mm segment of "
                        f"{traj.name!r} into {longest / spacing:.3g} waypoints (at most {MAX_WAYPOINTS}); choose a "
                        f"spacing of at least {longest / MAX_WAYPOINTS:.2g} mm")
    if ref.reach is None or force:
        return
    out = first_outside(traj, np.asarray(ref.reach))
    if out is not None:
        i, p = out
        raise UserError(f"trajectory {traj.name!r} leaves the reachable region of {ref.name!r} on its way to keypoint "
                        f"{i}, at [{p[0]:.1f}, {p[1]:.1f}] mm from the start ({ref.reach_source}); the grasp would "
                        "likely be lost there. Pass --force to trace it anyway (the run then stops, holding the "
                        "object, if the grasp weakens)")


def _check_seed(seed: int) -> None:
    if seed < 0:
        raise UserError(f"--seed must be >= 0, got {seed}")


def _setup(cfg: configmod.RunConfig, obj: registry.ObjectRef, seed: int) -> dict:
    """What a session is: backend, dimensions, object, variant, and its seed (what stays put
    between its runs, e.g. a simulated camera's mounting, is drawn from it)."""
    return {"backend": cfg.backend, "control_dim": registry.get(cfg.backend).control_dim,
            "pom_dims": cfg.algorithm.model.pom_dims, "object": obj.name, "object_spec": obj.spec,
            "variant": cfg.variant, "seed": seed}


def _info(command: str, cfg: configmod.RunConfig, obj: registry.ObjectRef, seed: int, **kw: Any) -> RunInfo:
    lp = cfg.algorithm.loop
    return RunInfo(command=command, variant=cfg.algorithm.variant, seed=seed, backend=cfg.backend, object=obj.name,
                   object_spec=obj.spec, sigma=cfg.algorithm.mpc.sigma, controller=cfg.algorithm.controller.kind,
                   alpha=lp.alpha, gamma=lp.gamma, waypoint_spacing=lp.waypoint_spacing, object_params=obj.params,
                   versions=versions(), **kw)


def _with_controller(cfg: configmod.RunConfig, controller: str | None) -> configmod.RunConfig:
    """``cfg`` with the controller the command line asks for (None: the configuration's)."""
    if controller is None:
        return cfg
    if controller not in CONTROLLER_KINDS:
        raise UserError(f"--controller must be one of {', '.join(CONTROLLER_KINDS)}, got {controller!r}")
    alg = cfg.algorithm
    return dataclasses.replace(cfg, algorithm=dataclasses.replace(
        alg, controller=dataclasses.replace(alg.controller, kind=typing.cast(ControllerKind, controller))))


def _trajectory(spec: str, cfg: configmod.RunConfig, mode: str | None, scale: float) -> Trajectory:
    """The trajectory file read with the configuration's reachable box (waypoints are checked)."""
    return load_trajectory(spec, scale=scale, mode=mode, box=cfg.algorithm.waypoints.box_mm)


def _new_folder(session_dir: str, what: str) -> None:
    p = Path(session_dir)
    if p.exists() and (not p.is_dir() or any(p.iterdir())):
        raise UserError(f"{session_dir}: {what} must be a new (or empty) folder")


def plan_explore(session_dir: str, obj: str | None, initial: int, config: ConfigArg = None,
                 variant: str | None = None, backend: str | None = None, seed: int = 0, condition: str = "") -> RunPlan:
    """N exploratory actions on a new grasp, then fit; creates the session or extends its dataset."""
    if initial < 2:
        raise UserError(f"--initial must be at least 2 (got {initial}): Eq. 4 needs two points")
    _check_seed(seed)
    existing = Session.open(session_dir) if Session.exists(session_dir) else None
    cfg = resolve_config(config, variant, backend, existing)
    d, a = split_initial(initial, cfg.algorithm.exploration.density_fraction)
    if existing is not None:
        ref = _session_object(existing, cfg, obj)
        existing.check_compatible(cfg.backend, registry.get(cfg.backend).control_dim, cfg.algorithm.model.pom_dims)
        create = None
    else:
        _new_folder(session_dir, "a new session")
        ref = _check_object(cfg, obj)
        create = _setup(cfg, ref, seed)
    return RunPlan("explore", Path(session_dir), cfg, ref, seed, _info("explore", cfg, ref, seed, initial=initial, d=d, a=a,
                                                                                condition=condition),
                   explore=initial, create=create)


def plan_trace(trajectory: str, session_dir: str, obj: str | None = None, initial: int = 20,
               config: ConfigArg = None, variant: str | None = None, backend: str | None = None,
               seed: int = 0, any_backend: bool = False, create: bool = False, condition: str = "",
               force: bool = False, controller: str | None = None, mode: str | None = None,
               scale: float = 1.0) -> RunPlan:
    """MPC tracing with the session's model (exploring first if it has none).

    A missing session is an error unless ``create``: then it is created and explored first,
    all in this one run (one log), as the sweep's cells do. ``mode`` (path or waypoints)
    overrides the trajectory file's; ``scale`` multiplies its keypoints.
    """
    check_scale(scale)
    _check_seed(seed)
    if initial < 0:
        raise UserError(f"--initial must be >= 0, got {initial}")
    if Session.exists(session_dir):
        session = Session.open(session_dir)
        cfg = _with_controller(resolve_config(config, variant, backend, session), controller)
        ref = _session_object(session, cfg, obj)
        session.check_compatible(cfg.backend, registry.get(cfg.backend).control_dim, cfg.algorithm.model.pom_dims,
                                 any_backend)
        setup = None
        model_from: str | None = str(session.path)
    else:
        if not create:
            raise UserError(f"{session_dir}: no such session; explore first (selfid explore --session {session_dir}) "
                            "or pass --create to explore and trace in one run")
        _new_folder(session_dir, "with --create, --session")
        cfg = _with_controller(resolve_config(config, variant, backend, None), controller)
        ref = _check_object(cfg, obj)
        if initial < 2:
            raise UserError(f"--initial {initial} is too few to explore a new session (at least 2)")
        setup = _setup(cfg, ref, seed)
        model_from = None
    traj = _trajectory(trajectory, cfg, mode, scale)
    check_trajectory(traj, cfg, ref, force)
    info = _info("trace", cfg, ref, seed, initial=initial, trajectory=traj.name, trajectory_file=str(trajectory),
                 model_from=model_from, condition=condition, mode=traj.mode, scale=scale)
    return RunPlan("trace", Path(session_dir), cfg, ref, seed, info, explore=initial, trajectory=traj,
                   create=setup, any_backend=any_backend)


def plan_transfer(source_dir: str, session_dir: str, obj: str, trajectory: str, config: ConfigArg = None,
                  variant: str | None = None, backend: str | None = None, seed: int = 0,
                  any_backend: bool = False, condition: str = "", force: bool = False,
                  controller: str | None = None, mode: str | None = None, scale: float = 1.0) -> RunPlan:
    """A new session on ``obj`` starting from the dataset and models of ``source_dir`` (Sec. IV-C),
    with no initial exploratory actions, then a trace."""
    check_scale(scale)
    _check_seed(seed)
    source = Session.open(source_dir)
    cfg = _with_controller(resolve_config(config, variant, backend, source), controller)
    traj = _trajectory(trajectory, cfg, mode, scale)
    ref = _check_object(cfg, obj)
    source.check_compatible(cfg.backend, registry.get(cfg.backend).control_dim, cfg.algorithm.model.pom_dims,
                            any_backend)
    if Path(session_dir).resolve() == Path(source_dir).resolve():
        raise UserError("--session must be a new folder, not the source session")
    if Session.exists(session_dir):
        raise UserError(f"{session_dir}: --session must be a new (or empty) folder for the new object")
    _new_folder(session_dir, "--session (the new object's)")
    check_trajectory(traj, cfg, ref, force)
    dataset, model = source.load_dataset(), source.load_model()
    if model is None:
        raise UserError(f"{source_dir}: the source session has no model to transfer (explore there first)")
    sha = source.manifest["artifacts"].get("model.joblib", {}).get("sha256")
    provenance = {"transferred_from": str(Path(source_dir).resolve()), "source_object": source.setup.get("object"),
                  "source_points": len(dataset) if dataset is not None else 0, "source_model_sha256": sha}
    info = _info("transfer", cfg, ref, seed, initial=0, trajectory=traj.name, trajectory_file=str(trajectory),
                 model_points=provenance["source_points"], transferred_from=provenance["transferred_from"],
                 source_object=provenance["source_object"], source_points=provenance["source_points"],
                 source_model_sha256=sha, condition=condition, mode=traj.mode, scale=scale)
    return RunPlan("transfer", Path(session_dir), cfg, ref, seed, info, trajectory=traj, create=_setup(cfg, ref, seed),
                   provenance=provenance, start_from=(dataset, model))


def explore(session_dir: str, obj: str | None, initial: int, config: ConfigArg = None, variant: str | None = None,
            backend: str | None = None, seed: int = 0, progress: Progress = no_progress, condition: str = "",
            live: Mirror | None = None) -> Outcome:
    return execute(plan_explore(session_dir, obj, initial, config, variant, backend, seed, condition), progress, live)


def trace(trajectory: str, session_dir: str, obj: str | None = None, initial: int = 20, config: ConfigArg = None,
          variant: str | None = None, backend: str | None = None, seed: int = 0, any_backend: bool = False,
          progress: Progress = no_progress, create: bool = False, condition: str = "", force: bool = False,
          controller: str | None = None, live: Mirror | None = None, mode: str | None = None,
          scale: float = 1.0) -> Outcome:
    return execute(plan_trace(trajectory, session_dir, obj, initial, config, variant, backend, seed, any_backend,
                              create, condition, force, controller, mode, scale), progress, live)


def transfer(source_dir: str, session_dir: str, obj: str, trajectory: str, config: ConfigArg = None,
             variant: str | None = None, backend: str | None = None, seed: int = 0, any_backend: bool = False,
             progress: Progress = no_progress, condition: str = "", force: bool = False,
             controller: str | None = None, live: Mirror | None = None, mode: str | None = None,
             scale: float = 1.0) -> Outcome:
    return execute(plan_transfer(source_dir, session_dir, obj, trajectory, config, variant, backend, seed,
                                 any_backend, condition, force, controller, mode, scale), progress, live)


__all__ = ["explore", "trace", "transfer", "plan_explore", "plan_trace", "plan_transfer", "Outcome"]
