"""`selfid calibrate`: fit the simulated hand to a real one's statistics, write a profile file.

The targets are the hand statistics (selfid_cli/calibrate/stats.py) of the reference data
(``--reference DIR``: the median of its objects), of a user's logs (RUNS: e.g. a `selfid
hardware characterize` log; the median of its objects), or a JSON file `selfid hand-stats
--json` wrote (``--targets``). The fit (fit.py) starts from ``--config`` (by default
configs/profiles/realhand_start.yaml: the hardware profile with the physics' starting values)
and writes the profile file ``--out``: the starting point's settings with the fitted
magnitudes, every other setting as shipped, usable with ``--config`` on any command.

Like with like: the reference's (and a JSON file's) statistics are matched by recordings of plans
like the reference's under its fixed 10 Hz stepping, fitting the servos' latency and lag too; a
user's logs (from `selfid hardware characterize`) by replaying that command's script on the
simulated hand, stepped as selfid steps a real one (settled), fitting the friction, the noise
and the slip rate (a settled step shows no latency or lag to fit).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import typer

from selfid_cli.errors import UserError


def targets_from(runs: list[str], reference: str | None, targets: str | None) -> tuple[dict[str, float], str]:
    """({statistic: value}, what they are) from exactly one of the three sources. What they are
    starts with 'the reference data' for the reference's (recorded like it: fixed 10 Hz plans)."""
    from selfid_cli.calibrate import handstats

    given = [n for n, v in (("RUNS", runs), ("--reference", reference), ("--targets", targets)) if v]
    if len(given) != 1:
        raise UserError(f"give exactly one of RUNS, --reference DIR or --targets JSON (got {', '.join(given) or 'none'})")
    if reference is not None:
        return handstats.median_of(handstats.reference_stats(reference)), f"the reference data in {reference} (median of objects)"
    if targets is not None:
        try:
            data = json.loads(Path(targets).read_text())
        except (OSError, ValueError) as exc:
            raise UserError(f"--targets {targets}: cannot read it as JSON ({exc})") from None
        median = (data.get("reference") or {}).get("median") if isinstance(data, dict) else None
        if median is None and isinstance(data, dict) and len(data.get("runs") or {}) == 1:
            median = next(iter(data["runs"].values())).get("median")
        if not isinstance(median, dict):
            raise UserError(f"--targets {targets}: no reference median and not exactly one group of runs "
                            "(write it with `selfid hand-stats ... --json`)")
        return {k: (math.nan if v is None else float(v)) for k, v in median.items()}, f"{targets}"
    groups = handstats.run_stats(runs)
    if len(groups) != 1:
        raise UserError(f"the runs are of {len(groups)} hands ({', '.join(groups) or 'none'}): calibrate to one at a time")
    return dict(next(iter(groups.values()))["median"]), f"{len(runs)} run input(s)"


def _diff(new: Any, old: Any) -> Any:
    """The fields of a nested dict ``new`` that differ from ``old`` (None: none)."""
    if isinstance(new, dict) and isinstance(old, dict):
        out = {k: d for k in new if (d := _diff(new[k], old.get(k))) is not None}
        return out or None
    return None if new == old else new


def profile_text(fit, shipped, what: str, command: str) -> str:
    """The profile file: comments saying where it comes from, then the sim settings that differ
    from the shipped ones (profile, effects, stepping)."""
    import yaml

    from selfid_cli.calibrate.fit import PARAMETERS, REPORTED, residual

    sim = _diff(dataclasses.asdict(fit.config), dataclasses.asdict(shipped)) or {}
    sim["profile"] = "hardware"
    if "stepping" in sim:  # the fixed regime is for calibration; runs step as the project does
        sim["stepping"].pop("mode", None)
    lines = [f"# Calibrated by `{command}`", f"# against {what}: {fit.evaluations} simulated recordings.",
             "# Fitted (each within its plausible range; docs/sim.md, \"Calibration\"):"]
    for k, v in fit.values.items():
        p = PARAMETERS[k]
        lines.append(f"#   {k} = {v:.4g}  (range {p.low:g}-{p.high:g}: {p.source})")
    lines.append("# Statistics, simulated (fixed 10 Hz stepping) / target, and the residual (sim - real) / (real / 2):")
    for s in REPORTED:
        sim_v, real = fit.stats.get(s, math.nan), fit.targets.get(s, math.nan)
        lines.append(f"#   {s:20s} {sim_v:9.4g} / {real:9.4g}   {residual(sim_v, real):+.2f}")
    body = yaml.safe_dump({"sim": sim}, sort_keys=False, default_flow_style=False)
    return "\n".join(lines) + "\n" + body


def calibrate(runs: list[str] = typer.Argument(None, help="Logs of the hand to match (MCAP files, session or sweep folders)."),
              reference: str | None = typer.Option(None, "--reference", help="Match the reference real-hand data in "
                                                   "this folder (*.npz; e.g. ../shared/reference/realhand)."),
              targets: str | None = typer.Option(None, "--targets", help="Match the statistics in this JSON file "
                                                 "(`selfid hand-stats --json`)."),
              out: str = typer.Option(..., "--out", help="The profile file to write (YAML; must not exist)."),
              config: str = typer.Option("configs/profiles/realhand_start.yaml", "--config", "-c", help="The settings to start from."),
              steps: int = typer.Option(300, "--steps", help="Steps per object of each simulated recording.", min=20),
              evals: int = typer.Option(40, "--evals", help="Budget of simulated recordings for the dynamics.", min=4),
              seed: int = typer.Option(0, "--seed", help="Seed of the simulated recordings."),
              quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress lines.")) -> None:
    """Fit the simulated hand's effect magnitudes to a real hand's statistics (docs/sim.md,
    "Calibration") and write them as a profile file for --config."""
    from rich.console import Console

    from selfid_cli.calibrate import fit as fit_mod
    from selfid_cli.calibrate.rollout import Recording
    from selfid_cli.config.run import load_run_config
    from selfid_cli.plants.sim.config import SimConfig, load_sim_config
    from selfid_cli.store import durable as storage

    target = Path(out)
    if target.exists():
        raise UserError(f"--out {out}: exists (not overwritten)")
    if not target.parent.is_dir():
        raise UserError(f"--out {out}: its folder does not exist")
    goal, what = targets_from(list(runs or []), reference, targets)
    start = load_run_config(config).plant
    if not isinstance(start, SimConfig):
        raise UserError(f"--config {config}: calibrate fits the simulated hand (backend sim)")
    con = Console(stderr=True, highlight=False, soft_wrap=True)
    progress = (lambda m: None) if quiet else (lambda m: con.print(m, markup=False))
    fit: tuple[str, ...]
    scales: tuple[str, ...]
    if what.startswith("the reference data") or targets is not None:  # a hand stepped at 10 Hz on long plans
        rec, fit, scales = Recording(steps=steps, seed=seed), fit_mod.DYNAMICS, tuple(fit_mod.SCALES)
    else:  # a hand recorded by `selfid hardware characterize`: its script, stepped as selfid steps it
        # on the default object (a user's mug has no simulated twin; the statistics are per typical step)
        rec = Recording(seed=seed, script="characterize", step_units=1.0, objects=("orange_cube",))
        fit, scales = ("tension_fraction",), ("white_mm", "slip_per_step")
    result = fit_mod.calibrate(start, goal, rec, fit=fit, max_evals=evals, progress=progress, scales=scales)
    command = "selfid calibrate " + " ".join([*(runs or []), *(["--reference", reference] if reference else []),
                                              *(["--targets", targets] if targets else []), "--config", config,
                                              "--steps", str(steps), "--evals", str(evals), "--seed", str(seed)])
    text = profile_text(result, load_sim_config(), what, command)
    with storage.writing(target, "cannot write the profile"):
        storage.atomic_write_bytes(target, text.encode())
    print(text, end="")
