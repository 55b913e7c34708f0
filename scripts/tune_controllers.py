"""Choose every controller's settings by one procedure on generated tuning tasks, then measure
them all under one rule on generated tasks with other seeds (issue 23).

    nice -n 10 .venv/bin/python scripts/tune_controllers.py --out runs/tune
    nice -n 10 .venv/bin/python scripts/tune_controllers.py --out runs/tune-limit2 --step-limit 2
    nice -n 10 .venv/bin/python scripts/tune_controllers.py --out runs/tune-start --anchor start
    .venv/bin/python scripts/tune_controllers.py --table runs/peers_gen runs/peers_gen_budget   # a sweep's rows

The rule, the same for every controller (``rule``): the hardware profile; the default variant's
exploration (12 initial actions, or the budget a row names); the same budget (loop.b adapting
actions when the error passes gamma, 60 MPC steps a keypoint); one bound on a step's control,
the actuators' headroom and ``--step-limit`` (controller.step_limit; default none); the trace
anchored where the hand is after exploration (``--anchor trace``, loop.anchor; ``start`` is the
paper's), and segment 1 reported apart all the same.

The procedure, the same for every controller: each has ``len(CANDIDATES[kind])`` = 4 candidate
settings (its own knobs); each candidate traces the tuning set (TUNE_*: generated objects and
trajectories with seeds 1000 and up, sim seed 1000); the candidate that finishes the most
tuning traces wins, ties broken by the lower mean error (Eq. 7) over its finished traces.

The measurement: the chosen settings (and the default's shipped ones, trust region off) on
MEASURE_* -- generated objects and trajectories with seeds 0..4 / 0..1, sim seeds 0 -- which no
tuning has seen; comparisons (configs/experiments/peers_gen.yaml) draw from seeds below 1000 too.
Every number printed is recomputed from the sweep's logs (selfid_cli/report).
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
from pathlib import Path

import numpy as np
import yaml

from selfid_cli.core.records import Phase
from selfid_cli.experiments.sweep import run_sweep
from selfid_cli.report.runs import Run, load_runs


def rule(step_limit: float | None, anchor: str, config: str | None = None) -> dict:
    """The overrides every row shares; with a profile file ``config`` (e.g. the calibrated
    configs/profiles/realhand.yaml) that file's plant settings, else the hardware profile's."""
    sim = {} if config else {"sim": {"profile": "hardware"}}
    return {**sim, "algorithm": {"loop": {"anchor": anchor}, "controller": {"step_limit": step_limit}}}

CANDIDATES: dict[str, list[dict]] = {
    "mpc": [{"mpc": {"trust_factor": f}} for f in (0.0, 1.0, 1.5, 3.0)],
    "broyden": [{"controller": {"lookahead": k}} for k in (1, 2, 3, 4)],
    "jacobian": [{"controller": {"lookahead": k}} for k in (1, 2, 3, 4)],
    "pf_jacobian": [{"controller": {"pf_noise": n, "pf_degrade_mm": d}} for n in (0.1, 0.3) for d in (0.5, 1.0)],
}
TUNE_OBJECTS = [f"gen:convex:{s}" for s in (1000, 1001, 1002)]
TUNE_TRAJECTORIES = ["gen:polygon:1000", "gen:curve:1000"]
TUNE_SEED = 1000
MEASURE_OBJECTS = [f"gen:convex:{s}" for s in range(5)]
MEASURE_TRAJECTORIES = ["gen:polygon:0", "gen:polygon:1", "gen:curve:0", "gen:curve:1"]
MEASURE_SEED = 0


def merge(a: dict, b: dict) -> dict:
    out = copy.deepcopy(a)
    for k, v in b.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def condition(base: dict, kind: str, settings: dict) -> dict:
    """The overrides of one row: the rule ``base``, the controller and its settings."""
    return merge(base, {"algorithm": merge({"controller": {"kind": kind}}, settings)})


def sweep(out: Path, name: str, conditions: dict[str, dict], objects: list[str], trajectories: list[str],
          initial: int, seed0: int, jobs: int, config: str | None = None) -> list[Run]:
    """Run one grid (resumable: a rerun skips finished cells) and read its runs back from the logs."""
    path = write_experiment(out, name, conditions, objects, trajectories, initial, seed0, jobs, config)
    run_sweep(str(path), jobs=jobs, progress=False)
    return [r for r in load_runs([str(out / name)]) if r.command != "explore"]


def write_experiment(out: Path, name: str, conditions: dict[str, dict], objects: list[str], trajectories: list[str],
                     initial: int, seed0: int, jobs: int, config: str | None = None) -> Path:
    """The experiment file of one grid, OUT/NAME.yaml (its cells go to OUT/NAME); ``config``: a
    run config (profile) file applied to every cell, as an experiment's ``config:``."""
    exp = {"name": name, "out": str(out / name), "n_jobs": jobs, **({"config": str(Path(config).resolve())} if config else {}),
           "conditions": conditions,
           "grid": {"condition": list(conditions), "variant": ["default"], "object": objects,
                    "trajectory": trajectories, "initial": [initial], "sigma": [0.1], "repeats": 1, "seed0": seed0}}
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}.yaml"
    path.write_text(yaml.safe_dump(exp, sort_keys=False))
    return path


def stats(runs: list[Run]) -> dict:
    """What a row of the measurement reports, over its traces (errors: Eq. 7 as logged, mm)."""
    done = [r for r in runs if r.finished]
    means = [m for m in (r.error_mean() for r in done) if m is not None]
    seg1 = [m for m in (r.error_segment(True) for r in done) if m is not None]
    rest = [m for m in (r.error_segment(False) for r in done) if m is not None]
    first = [float(np.max(r.errors[:3])) for r in runs if len(r.errors)]
    worst = [m for m in (r.error_all(stat=np.max) for r in runs) if m is not None]
    return {"traces": len(runs), "finished": len(done),
            "mean": float(np.mean(means)) if means else None, "median": float(np.median(means)) if means else None,
            "segment1": float(np.mean(seg1)) if seg1 else None, "after1": float(np.mean(rest)) if rest else None,
            "worst_step": max(worst) if worst else None, "worst_first3": max(first) if first else None,
            "adapt": float(np.mean([r.phases.count(Phase.ADAPT) for r in runs])) if runs else None}


def by_condition(runs: list[Run]) -> dict[str, list[Run]]:
    out: dict[str, list[Run]] = {}
    for r in runs:
        out.setdefault(r.info.condition if r.info else "", []).append(r)
    return out


def fmt(v, digits=3) -> str:
    return "-" if v is None else (f"{v:.{digits}f}" if isinstance(v, float) else str(v))


def table(rows: list[tuple[str, dict]]) -> str:
    head = ("| row | finished | mean error (mm) | median trace (mm) | segment 1 (mm) | segments 2+ (mm) | "
            "worst step, all traces (mm) | worst of first 3 MPC steps (mm) | adapting actions (mean) |")
    lines = [head, "|" + "---|" * 9]
    for name, s in rows:
        lines.append(f"| {name} | {s['finished']}/{s['traces']} | {fmt(s['mean'])} | {fmt(s['median'])} | "
                     f"{fmt(s['segment1'])} | {fmt(s['after1'])} | {fmt(s['worst_step'])} | {fmt(s['worst_first3'])} | "
                     f"{fmt(s['adapt'], 1)} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/tune", help="output folder (the sweeps, tuning.md, tuning.json)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--step-limit", type=float, default=None, help="controller.step_limit for every controller (default none)")
    ap.add_argument("--anchor", choices=("trace", "start"), default="trace", help="loop.anchor for every controller")
    ap.add_argument("--config", default=None, metavar="PROFILE", help="a profile (run config) file for every cell, e.g. "
                    "configs/profiles/realhand.yaml (default: the hardware profile)")
    ap.add_argument("--table", nargs="+", metavar="SWEEP", help="only print the measurement table of these sweep "
                    "folders (e.g. runs/peers_gen), a row per condition and initial actions")
    args = ap.parse_args(argv)
    if args.table:
        runs = [r for f in args.table for r in load_runs([f]) if r.command != "explore"]  # each sweep apart
        groups: dict[str, list[Run]] = {}
        for r in runs:  # a row per condition, axis values (but sigma) and initial actions
            axes = "".join(f", {k.rsplit('.', 1)[-1]} {v}" for k, v in sorted((r.info.axes if r.info else {}).items())
                           if k != "algorithm.mpc.sigma")
            row = f"{r.info.condition if r.info else ''}{axes}".lstrip(", ")
            groups.setdefault(f"{row}, {r.initial} initial", []).append(r)
        print(table([(k, stats(v)) for k, v in sorted(groups.items())]))
        return 0
    base = rule(args.step_limit, args.anchor, args.config)
    out = Path(args.out)
    # 1. tuning: every candidate of every controller on the tuning set
    tune_conds = {f"{kind}-{i}": condition(base, kind, c) for kind, cands in CANDIDATES.items() for i, c in enumerate(cands)}
    tuned = by_condition(sweep(out, "tuning", tune_conds, TUNE_OBJECTS, TUNE_TRAJECTORIES, 12, TUNE_SEED, args.jobs, args.config))
    chosen, tune_rows = {}, []
    for kind, cands in CANDIDATES.items():
        scored = []
        for i, c in enumerate(cands):
            s = stats(tuned.get(f"{kind}-{i}", []))
            tune_rows.append((f"{kind} {json.dumps(c)}", s))
            scored.append((-s["finished"], s["mean"] if s["mean"] is not None else np.inf, i))
        chosen[kind] = cands[min(scored)[2]]
    # 2. measurement on held-out generated tasks, every controller under the rule
    rows = {"mpc (shipped settings)": ("mpc", CANDIDATES["mpc"][0], 12),
            **{f"{kind} (chosen)": (kind, chosen[kind], 12) for kind in CANDIDATES},
            "mpc (chosen), 6 initial": ("mpc", chosen["mpc"], 6),
            "pf_jacobian (chosen), 5 initial (the paper's ~5.4 iterations)": ("pf_jacobian", chosen["pf_jacobian"], 5)}
    measured = []
    for initial in sorted({r[2] for r in rows.values()}, reverse=True):
        names = {n: v for n, v in rows.items() if v[2] == initial}
        conds = {}
        for kind, c, _ in names.values():
            conds.setdefault(json.dumps([kind, c]), (f"m{len(conds)}", condition(base, kind, c)))
        runs = by_condition(sweep(out, f"measure-n{initial}", {k: v for k, v in conds.values()},
                                  MEASURE_OBJECTS, MEASURE_TRAJECTORIES, initial, MEASURE_SEED, args.jobs, args.config))
        for n, (kind, c, _) in names.items():
            measured.append((n, stats(runs.get(conds[json.dumps([kind, c])][0], []))))
    text = (f"Rule: {json.dumps(base)}" + (f", profile file {args.config}" if args.config else "") + "\n\n"
            f"## Tuning ({len(TUNE_OBJECTS) * len(TUNE_TRAJECTORIES)} traces a candidate: {', '.join(TUNE_OBJECTS)} x "
            f"{', '.join(TUNE_TRAJECTORIES)}, sim seed {TUNE_SEED}, 12 initial actions)\n\n{table(tune_rows)}\n\n"
            f"chosen: {json.dumps(chosen)}\n\n"
            f"## Measurement ({len(MEASURE_OBJECTS) * len(MEASURE_TRAJECTORIES)} traces a row: "
            f"{', '.join(MEASURE_OBJECTS)} x {', '.join(MEASURE_TRAJECTORIES)}, sim seed {MEASURE_SEED})\n\n"
            f"{table(measured)}\n")
    (out / "tuning.md").write_text(text)
    (out / "tuning.json").write_text(json.dumps({"chosen": chosen, "tuning": tune_rows, "measurement": measured},
                                                indent=1, default=str))
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
