"""The typer wiring of `selfid hand-stats` (registered by selfid_cli/cli.py with ``register``)."""

from __future__ import annotations

from pathlib import Path

import typer

from selfid_cli.errors import UserError


def hand_stats(runs: list[str] = typer.Argument(None, help="MCAP logs, session or sweep folders (any backend)."),
               reference: str | None = typer.Option(None, "--reference", help="Folder of the real-hand reference "
                                                    "data (*.npz; e.g. ../shared/reference/realhand)."),
               json_out: str | None = typer.Option(None, "--json", help="Also write the statistics here (JSON).")) -> None:
    """The hand statistics of runs beside the real hand's: noise, response, reversals, return,
    slips, drift, grasp losses, predictability (docs/sim.md, "Hand statistics").

    Logs are grouped by hand (sim:ideal, sim:hardware, hardware: the real one) and object; a group's value is the median
    over its objects, the ratio is to the reference's median of objects.
    """
    from rich.console import Console

    from selfid_cli.calibrate import handstats
    from selfid_cli.store import durable as storage

    if not runs and reference is None:
        raise UserError("give runs (MCAP logs, session or sweep folders) or --reference DIR, or both")
    target = Path(json_out) if json_out else None
    if target is not None and not target.parent.is_dir():
        raise UserError(f"--json {json_out}: its folder does not exist")
    result = handstats.compare(list(runs or []), reference)
    out = Console(highlight=False, soft_wrap=True)
    for line in handstats.table_lines(result):
        out.print(line, markup=False)
    if target is not None:
        with storage.writing(target, "cannot write the statistics"):
            storage.atomic_write_json(target, result)
        out.print(str(target), markup=False)


def characterize(out: str = typer.Option(..., "--out", help="The log to write (a new .mcap file)."),
                 obj: str | None = typer.Option(None, "--object", "-o", help="The object held (a name or an object "
                                                "file; the hand's own backend: a label). Default: the backend's."),
                 backend: str | None = typer.Option(None, "--backend", "-b", help="'hardware' (the real hand), "
                                                    "'sim', or any registered backend. Default: the configuration's."),
                 config: str | None = typer.Option(None, "--config", "-c", help="A run configuration file "
                                                   "(e.g. 'backend: hardware' and 'hardware: my_model_o.yaml')."),
                 seed: int = typer.Option(0, "--seed", help="Seed of the plant's randomness (the simulator)."),
                 quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress line.")) -> None:
    """A short scripted session for the hand's statistics: rest, out-and-back jogs of 2, 1 and 0.5
    units, held displacements, reversals (about 240 steps); writes an ordinary selfid log that
    `selfid hand-stats` reads (docs/hardware.md, "Characterize your hand").

    Every step goes through the plant: clipped to the calibrated travel, torque released at the end,
    on a fault and on Ctrl-C. Exit 0 when the script ran to its end, 1 when the plant stopped it.
    """
    from rich.console import Console

    from selfid_cli.calibrate import characterize as ch

    con = Console(highlight=False, soft_wrap=True)
    err = Console(stderr=True, highlight=False, soft_wrap=True)
    show = not quiet and err.is_terminal

    def progress(i: int, n: int) -> None:
        if show:
            err.print(f"\rcharacterize {i}/{n}", end="", markup=False)

    outcome = ch.characterize(obj, backend, config, out, seed, progress)
    if show:
        err.print("", markup=False)
    con.print(f"status    {outcome.status}" + (f": {outcome.reason}" if outcome.reason else ""), markup=False)
    con.print(f"steps     {outcome.steps}", markup=False)
    con.print(f"log       {out}", markup=False)
    if outcome.status != "finished":
        raise typer.Exit(1)


def register(app: typer.Typer, hardware_app: typer.Typer) -> None:
    """Add `hand-stats`, `calibrate` and `hardware characterize` to the command line."""
    from selfid_cli.calibrate.calibrate_cli import calibrate

    app.command("hand-stats", short_help="How a hand responds to its controls, beside a real hand's.")(hand_stats)
    app.command("calibrate", short_help="Fit the simulated hand to a real hand's statistics; write a profile.")(calibrate)
    hardware_app.command("characterize", short_help="A short scripted session for `hand-stats`.")(characterize)
