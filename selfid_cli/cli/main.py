"""The `selfid` command line: parse, build from config, call selfid_cli.runs.plan, print.

User mistakes (UserError, bad options) print one line ``selfid: error: ...`` and exit 2; a
session file that cannot be written (StorageError) one line and exit 1. SIGINT, SIGTERM and SIGHUP
stop a run cleanly (selfid_cli.runs.signals) and exit 130, 143 and 129.
"""

from __future__ import annotations

import json
import signal
import sys

import typer

from selfid_cli import __version__
from selfid_cli.calibrate import cli as calibrate_cli
from selfid_cli.cli.console import console
from selfid_cli.cli.live import LIVE_WAIT, live_port, optional_values
from selfid_cli.cli.live import run as live_run
from selfid_cli.config.resources import shipped_names
from selfid_cli.errors import UserError
from selfid_cli.runs import signals

try:  # typer >= 0.17 vendors click
    from typer._click import exceptions as _click_exc
except ImportError:  # pragma: no cover - older typer with click installed
    import click.exceptions as _click_exc  # type: ignore[no-redef]

# plain (click) help: flags are shown as flags, without a value
app = typer.Typer(
    name="selfid", add_completion=True, no_args_is_help=True, pretty_exceptions_enable=False, rich_markup_mode=None,
    help="Self-identification and MPC of in-hand manipulation on a Yale OpenHand Model O: explore a "
         "new grasp with a few actions, learn GP models of how the controls move the object, trace "
         "paths with MPC. Runs on a simulated hand (MuJoCo, the default) or the real one.")
plant_app = typer.Typer(no_args_is_help=True, rich_markup_mode=None, help="Check a plant backend before trusting it.")
hardware_app = typer.Typer(no_args_is_help=True, rich_markup_mode=None, help="The real Model O: servos and camera.")
session_app = typer.Typer(no_args_is_help=True, rich_markup_mode=None, help="Maintain session folders.")
app.add_typer(plant_app, name="plant")
app.add_typer(hardware_app, name="hardware")
app.add_typer(session_app, name="session")
calibrate_cli.register(app, hardware_app)

out = console(highlight=False, soft_wrap=True)
err = console(stderr=True, highlight=False, soft_wrap=True)

TRAJECTORIES = ", ".join(shipped_names("trajectories"))
OBJECTS = ("a shipped name (pill_bottle, mustard_bottle, apple, orange_cube, toy_airplane), a generated one "
           "(gen:convex:SEED) or a path to an object YAML file")
ExploreSessionOpt = typer.Option(..., "--session", "-s", help="Session folder: created if new, else extended.")
TraceSessionOpt = typer.Option(..., "--session", "-s", help="Session folder (an existing session; with --create, "
                               "a new folder).")
ObjectOpt = typer.Option(None, "--object", "-o", help=f"Object: {OBJECTS}. Default: the session's, else orange_cube.")
ConfigOpt = typer.Option(None, "--config", "-c", help="A YAML file overriding the configuration (see docs/configuration.md).")
VariantOpt = typer.Option(None, "--variant", help="Algorithm preset: 'default' or 'paper' (the paper as written).")
BackendOpt = typer.Option(None, "--backend", "-b", help="'sim' (MuJoCo, default), 'hardware', or any registered backend.")
SeedOpt = typer.Option(0, "--seed", help="Seed of all randomness of the run (plant noise, exploration, MPC).")
QuietOpt = typer.Option(False, "--quiet", "-q", help="No progress bar.")
ForceOpt = typer.Option(False, "--force", help="Trace a trajectory that leaves the object's known reachable region "
                        "anyway (the grasp-margin stop still applies).")
ControllerOpt = typer.Option(None, "--controller", help="What chooses the controls: mpc (Alg. 3, default), broyden "
                             "(Broyden-updated Jacobian), jacobian (windowed affine fit) or pf_jacobian (Grace et al. "
                             "2024: particle filter over inverse Jacobians). Default: the configuration's.")
ApartOpt = typer.Option(False, "--apart", help="On an existing session: run without adding this run's points to its "
                        "dataset and model (the run is logged); needed for another plant profile than the session's.")
LiveOpt = typer.Option(None, "--live", min=0, max=65535, metavar="[PORT]",
                       help="Stream the run to Foxglove while it runs: a WebSocket server on 127.0.0.1:PORT "
                            "(8765 if no port given; see docs/logs.md). Needs the extra 'live'.")
LiveWaitOpt = typer.Option(None, "--live-wait", min=0.0, metavar="[SECONDS]",
                           help="With the live view (implies --live): hold the run, before its first action, until "
                                f"a client subscribes, at most SECONDS ({LIVE_WAIT:g} if none given); then it runs "
                                "anyway.")
JsonOpt = typer.Option(False, "--json", help="Print the summary as one JSON object on stdout (nothing else there).")


def _version(value: bool) -> None:
    if value:
        out.print(f"selfid {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="Show the version and exit.")) -> None:
    pass


def _backend(value: str | None) -> str | None:
    if value is not None:
        from selfid_cli.plants import registry
        if value not in registry.names():
            raise UserError(f"--backend must be one of {', '.join(registry.names())}, got {value!r}")
    return value


def _finish(outcome, as_json: bool = False) -> None:
    """Print the run's summary (as text, or with --json one JSON object); exit 0 (finished),
    1 (not finished), 128 + n (stopped by signal n)."""
    from selfid_cli.cli.progress import summary_json, summary_lines
    from selfid_cli.core.records import RunStatus
    with signals.deferred():  # a signal now would cut the summary of a run that is saved already
        if as_json:
            print(summary_json(outcome), flush=True)  # plain print: rich would wrap or style it
        else:
            for line in summary_lines(outcome):
                print(line, flush=True)  # plain text: rich would read brackets in a path as markup
    late = outcome.late_signal or signals.take()
    if outcome.signal is not None:  # the run was stopped by it, and saved
        if outcome.signal != signal.SIGINT:
            err.print(f"selfid: stopped by {signals.name(outcome.signal)} (exit {signals.exit_code(outcome.signal)})",
                      markup=False)
        raise typer.Exit(signals.exit_code(outcome.signal))
    if late is not None:
        err.print(f"selfid: {signals.name(late)} after the run was saved (as {outcome.status}); stopping",
                  markup=False)
        raise typer.Exit(signals.exit_code(late))
    if outcome.status == RunStatus.INTERRUPTED:
        raise typer.Exit(130)
    if outcome.status != RunStatus.FINISHED:
        raise typer.Exit(1)


def _written(result, out_dir: str, as_json: bool) -> None:
    """A report's or an export's notes (stderr) and files: one a line, or with --json one object."""
    for note in result.notes:
        err.print(f"selfid: {note}", markup=False)
    if as_json:
        print(json.dumps({"out": str(out_dir), "written": [str(p) for p in result.written], "notes": result.notes}))
        return
    for path in result.written:
        out.print(str(path))


def _at_least(name: str, value: int | None, low: int) -> None:
    if value is not None and value < low:
        raise UserError(f"{name} must be at least {low}, got {value}")


ModeOpt = typer.Option(None, "--mode", help="path: trace the keypoints as a path (Alg. 1); waypoints: stop on each "
                                            "one until the error stays under algorithm.waypoints.tolerance_mm (default: "
                                            "the file's mode; task files: waypoints).")
ScaleOpt = typer.Option(1.0, "--scale", help="Multiply the trajectory's keypoints by this (recorded in the log).")


@app.command(short_help="Explore a new grasp and fit the GP models Gamma and Gamma^-1.")
def explore(session: str = ExploreSessionOpt, obj: str | None = ObjectOpt,
            initial: int = typer.Option(20, "--initial", "-n", help="Initial exploratory actions d + a (Alg. 2)."),
            backend: str | None = BackendOpt, config: str | None = ConfigOpt,
            variant: str | None = VariantOpt, seed: int = SeedOpt, quiet: bool = QuietOpt,
            live: int | None = LiveOpt, apart: bool = ApartOpt, live_wait: float | None = LiveWaitOpt,
            as_json: bool = JsonOpt) -> None:
    """Explore a new grasp: N exploratory actions, then fit the GP models Gamma and Gamma^-1.

    Creates the session, or extends an existing one's dataset with a new grasp's actions.
    """
    from selfid_cli.runs import plan as core_app
    from selfid_cli.runs.requests import ExploreRequest
    req = ExploreRequest(session=session, object=obj, initial=initial, config=config, variant=variant,
                         backend=backend, seed=seed, apart=apart)
    outcome = live_run(err, quiet, live_port(live, live_wait), live_wait, lambda p, lv: core_app.run(req, progress=p, live=lv))
    _finish(outcome, as_json)


@app.command(short_help="Trace a trajectory with MPC, adapting the model as it goes.")
def trace(trajectory: str = typer.Argument(..., help=f"Trajectory: {TRAJECTORIES}, a generated one (gen:polygon:SEED, "
                                           "gen:curve:SEED) or a path to a YAML file."),
          session: str = TraceSessionOpt, obj: str | None = ObjectOpt,
          initial: int = typer.Option(20, "--initial", "-n", help="Initial exploratory actions if the session has no model yet."),
          backend: str | None = BackendOpt, config: str | None = ConfigOpt,
          variant: str | None = VariantOpt, seed: int = SeedOpt,
          any_backend: bool = typer.Option(False, "--any-backend", help="Use a model learned on another backend."),
          create: bool = typer.Option(False, "--create", help="Create the session if it does not exist: explore "
                                      "(--initial actions) and trace in one run."),
          force: bool = ForceOpt, controller: str | None = ControllerOpt, quiet: bool = QuietOpt,
          live: int | None = LiveOpt, mode: str | None = ModeOpt, scale: float = ScaleOpt,
          apart: bool = ApartOpt, live_wait: float | None = LiveWaitOpt, as_json: bool = JsonOpt) -> None:
    """Trace a trajectory with MPC (Alg. 1, 3), updating the model when the error exceeds gamma.

    Uses the session's model; a session without one explores first (--initial actions). With
    --mode waypoints (or a waypoints file) it stops on each keypoint and records its final error.
    """
    from selfid_cli.runs import plan as core_app
    from selfid_cli.runs.requests import TraceRequest
    req = TraceRequest(trajectory=trajectory, session=session, object=obj, initial=initial, config=config,
                       variant=variant, backend=backend, seed=seed, any_backend=any_backend, create=create,
                       force=force, controller=controller, mode=mode, scale=scale, apart=apart)
    outcome = live_run(err, quiet, live_port(live, live_wait), live_wait, lambda p, lv: core_app.run(req, progress=p, live=lv))
    _finish(outcome, as_json)


@app.command(short_help="Start a new object from another session's model.")
def transfer(trajectory: str = typer.Argument(..., help="Trajectory to trace on the new object."),
             source: str = typer.Option(..., "--from", help="Session whose dataset and models to start from."),
             session: str = typer.Option(..., "--session", "-s", help="New session folder for the new object."),
             obj: str = typer.Option(..., "--object", "-o", help="The new object (name or path)."),
             backend: str | None = BackendOpt,
             config: str | None = ConfigOpt, variant: str | None = VariantOpt, seed: int = SeedOpt,
             any_backend: bool = typer.Option(False, "--any-backend", help="Use a model learned on another backend."),
             force: bool = ForceOpt, controller: str | None = ControllerOpt, quiet: bool = QuietOpt,
             live: int | None = LiveOpt, mode: str | None = ModeOpt, scale: float = ScaleOpt,
             live_wait: float | None = LiveWaitOpt, as_json: bool = JsonOpt) -> None:
    """Start a new object from a model saved on another (Sec. IV-C): no initial exploratory actions."""
    from selfid_cli.runs import plan as core_app
    from selfid_cli.runs.requests import TransferRequest
    req = TransferRequest(source=source, session=session, object=obj, trajectory=trajectory, config=config,
                          variant=variant, backend=backend, seed=seed, any_backend=any_backend, force=force,
                          controller=controller, mode=mode, scale=scale)
    outcome = live_run(err, quiet, live_port(live, live_wait), live_wait, lambda p, lv: core_app.run(req, progress=p, live=lv))
    _finish(outcome, as_json)


@app.command(short_help="The paper's figures and a summary table from MCAP logs alone.")
def report(runs: list[str] = typer.Argument(..., help="MCAP logs, session folders or sweep folders."),
           out_dir: str = typer.Option(..., "--out", help="Folder for the figures (PNG, PDF) and tables (CSV, Markdown)."),
           skip_bad: bool = typer.Option(False, "--skip-bad", help="Report without the logs that cannot be read "
                                         "(each is named) instead of refusing."),
           pool: bool = typer.Option(False, "--pool", help="Pool runs of different experiments (sweeps), and runs "
                                     "that differ in a setting (kept apart by default), in one report."),
           as_json: bool = typer.Option(False, "--json", help="Print what was written (and the notes) as one JSON "
                                        "object on stdout."),
           success_mm: list[float] = typer.Option([], "--success-mm", help="Waypoints: a final error under this (mm) "
                                                  "is a success; repeat for several (default 0.5 and 1).")) -> None:
    """Regenerate the paper's figures and a summary table from MCAP logs alone.

    Every log is read whole: a file that is not a selfid log, or one corrupt before its end, is
    named and refused (exit 2) unless --skip-bad; a log cut short by a killed run is reported,
    marked incomplete. A run found twice (the same file through two paths, or a copy) counts once.
    """
    from selfid_cli import report as report_mod
    result = report_mod.report(runs, out_dir, skip_bad=skip_bad, pool=pool, success_mm=success_mm)
    _written(result, out_dir, as_json)


@app.command(short_help="Export runs for other tools: ROS 2 bags, NumPy or CSV files.")
def export(runs: list[str] = typer.Argument(..., help="MCAP logs, session folders or sweep folders."),
           to: str = typer.Option(..., "--to", help="ros2 (a rosbag2 per log, MCAP storage, standard ROS 2 types; "
                                  "needs the extra 'ros'), npz or csv (each session's dataset, each log's steps)."),
           out_dir: str = typer.Option(..., "--out", help="Folder for the exports (nothing in it is overwritten)."),
           as_json: bool = typer.Option(False, "--json", help="Print what was written as one JSON object.")) -> None:
    """Export runs for other tools: ROS 2 bags, or the dataset and the steps as NumPy or CSV files."""
    from selfid_cli.logs.export import export as export_runs
    result = export_runs(runs, to, out_dir)
    _written(result, out_dir, as_json)


@app.command(short_help="Run an experiment grid, each cell a session; resumable.")
def sweep(experiment: str = typer.Argument(..., help="Experiment YAML (a shipped name in configs/experiments or a path)."),
          jobs: int | None = typer.Option(None, "--jobs", "-j", help="Parallel jobs, >= 1 or -1 for all cores "
                                          "(default: the file's n_jobs)."),
          quiet: bool = QuietOpt) -> None:
    """Run an experiment grid, each cell an ordinary session; resumable.

    Ctrl-C, SIGTERM or SIGHUP stop every cell in flight cleanly (recorded 'interrupted', run
    again on the next sweep); the workers end with the sweep, even one killed outright. Exit 1
    when a cell could not run (status error or failed).
    """
    from selfid_cli.experiments import sweep as sweep_mod
    if jobs != -1:
        _at_least("--jobs", jobs, 1)
    result = sweep_mod.run_sweep(experiment, jobs=jobs, console=err, progress=not quiet)
    for line in sweep_mod.summary_lines(result):
        out.print(line)
    if result.stopped_by is not None:
        raise typer.Exit(signals.exit_code(result.stopped_by))
    if any(r["status"] in sweep_mod.BROKEN for r in result.results):
        raise typer.Exit(1)  # a cell that could not run is no result: the summary names each


@plant_app.command("check")
def plant_check(obj: str | None = typer.Option(None, "--object", "-o", help=f"Object: {OBJECTS}. Default: orange_cube."),
                backend: str | None = BackendOpt, config: str | None = ConfigOpt,
                steps: int = typer.Option(300, "--steps", help="Random-walk increments."),
                rays: int = typer.Option(24, "--rays", help="Rays of the workspace scan."),
                verify: bool = typer.Option(True, "--verify/--no-verify", help="Drive to the box corners to confirm it."),
                seed: int = SeedOpt, quiet: bool = QuietOpt) -> None:
    """Random walk and workspace scan: grasp held?, reachable box, sensitivity, step time."""
    from selfid_cli.cli import plantcheck as plantcheck_cli
    _at_least("--steps", steps, 1)
    _at_least("--rays", rays, 3)
    ok = plantcheck_cli.run(obj or "orange_cube", _backend(backend), config, steps, rays, verify, seed, out,
                            progress=not quiet and err.is_terminal)
    if not ok:
        raise typer.Exit(1)


@hardware_app.command("check")
def hardware_check(config: str = typer.Option("model_o", "--config", "-c", help="Hardware config (name in configs/ or path)."),
                   jog: bool = typer.Option(False, "--jog", help="Move each control a small step and back; report the POM motion."),
                   frames: int = typer.Option(30, "--frames", help="Frames to grab for the tracker check.")) -> None:
    """Ping the servos, grab frames, find the tag, print the POM and the frame rate."""
    from selfid_cli.plants.hardware import check
    _at_least("--frames", frames, 1)
    ok = check.run(config, jog=jog, frames=frames, console=out)
    if not ok:
        raise typer.Exit(1)


@hardware_app.command("emulate")
def hardware_emulate(ids: str = typer.Option("0,1,2,3", "--ids", help="Ids of the emulated servos, comma-separated."),
                     baud: int = typer.Option(57600, "--baud", help="Baud rate they answer at (silence at any other)."),
                     seconds: float | None = typer.Option(None, "--seconds", help="Stop after this many seconds "
                                                             "(default: run until Ctrl-C)."),
                     frames_dir: str | None = typer.Option(None, "--frames-dir", help="Also write rendered frames "
                                                              "of the tag of configs/model_o.yaml here, for camera.source."),
                     frame_count: int = typer.Option(30, "--frame-count", help="Frames written to --frames-dir.")) -> None:
    """Emulated XM430 servos on a pseudo-terminal: try the hardware backend without a hand.

    Prints the port to put in servos.port, then answers dynamixel-sdk as the servos would.
    """
    from selfid_cli.plants.hardware import emulate
    emulate.run(ids, baud, seconds, frames_dir, frame_count, out=out, err=err)


@session_app.command("migrate")
def session_migrate(session: str = typer.Argument(..., help="A session folder of format 1 (joblib files).")) -> None:
    """Convert a session of format 1 (dataset and model as joblib pickles) to array files.

    No command loads the old files, whose loading could run code; this reads them admitting only
    numpy arrays and selfid's model classes, after checking their sha256 against the manifest.
    """
    from selfid_cli.store.migrate import migrate
    for line in migrate(session):
        out.print(f"migrated  {line}", markup=False)


def main(argv: list[str] | None = None) -> None:
    args = optional_values(sys.argv[1:] if argv is None else list(argv))
    command = typer.main.get_command(app)
    try:
        # one BLAS thread, also for the libraries loaded later (selfid_cli/runs/threads.py); sweep
        # workers run one thread too, so every cell computes the same as a command
        from selfid_cli.runs.threads import one_thread
        # stop signals by a flag for the whole command: the first stops it, a burst cannot cut the
        # cleanup (torque off, the run saved) short
        try:
            with signals.guard(exiting=True), one_thread():
                code = command.main(args=args, prog_name="selfid", standalone_mode=False)
        finally:
            if argv is None:  # the process's own command (not a caller's): it ends after this
                signals.exit_on_late_signal()
    except SystemExit as exc:
        stop = signals.stopping()
        if stop is not None and exc.code == signals.exit_code(stop):
            err.print(f"selfid: stopped by {signals.name(stop)} (exit {exc.code})", markup=False)
        raise
    except UserError as exc:
        for line in getattr(exc, "problems", ()):  # several bad files (a report): one line each
            err.print(f"selfid: error: {line}", markup=False, soft_wrap=True)
        err.print(f"selfid: error: {exc}", markup=False, soft_wrap=True)
        sys.exit(exc.exit_code)
    except _click_exc.NoArgsIsHelpError as exc:  # bare `selfid` (or `selfid plant`): the help
        out.print(exc.ctx.get_help(), markup=False)
        sys.exit(0)
    except _click_exc.UsageError as exc:
        hint = f" (try 'selfid {exc.ctx.info_name if exc.ctx and exc.ctx.parent else ''} --help')".replace("  ", " ")
        err.print(f"selfid: error: {exc.format_message()}{hint}", markup=False, soft_wrap=True)
        sys.exit(2)
    except typer.Abort:
        err.print("selfid: aborted", markup=False)
        sys.exit(130)
    except KeyboardInterrupt:
        err.print("selfid: interrupted", markup=False)
        sys.exit(130)
    except OSError as exc:  # a file the run needed: one line, never a traceback
        err.print(f"selfid: error: {exc}", markup=False, soft_wrap=True)
        sys.exit(1)
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
