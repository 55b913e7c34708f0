"""The hand statistics of the reference real-hand data beside the simulated profiles', recorded
like with like: the calibration's plans (selfid_cli/calibrate/rollout.py) under the reference's
fixed 10 Hz stepping, on the three objects closest to the reference's. A statistic passes when
it is within a factor 1.5 of the real median or inside the real objects' range.

Data: the reference folder (Azulay, Ben-David, Sintov, RA-L 2022; osheraz/haptic_pose_estimation),
read from where it is, never copied.

    .venv/bin/python benchmarks/realhand_stats.py --real-data ../shared/reference/realhand \\
        [--profiles ideal,hardware,configs/profiles/realhand.yaml] [--steps 400] [--seed 1] [--replay N]

``--replay N``: instead of the calibration's plans, the reference's OWN recorded controls: N
episodes of each reference object (drawn with the seed), each control divided by the data's
typical step and times the profile's fitted typical step (action units), replayed on the
object's simulated counterpart (rollout.REPLAY_OBJECTS) under the same fixed 10 Hz stepping; the
real statistics of those same episodes are printed beside the whole data's (both divided by the
typical step of the whole data: a few episodes' own median step can be another of its sizes).
"""

from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np

from selfid_cli.calibrate.fit import REPORTED
from selfid_cli.calibrate.handstats import median_of, reference_stats
from selfid_cli.calibrate.readers import read_reference, reference_files, reference_plans
from selfid_cli.calibrate.rollout import REPLAY_OBJECTS, Recording, record
from selfid_cli.calibrate.series import Series, typical_step
from selfid_cli.calibrate.stats import hand_stats
from selfid_cli.config.run import load_run_config
from selfid_cli.plants.sim.config import load_sim_config


def profile(name: str):
    if name in ("ideal", "hardware"):
        return dataclasses.replace(load_sim_config(), profile=name)
    return load_run_config(name).plant


def step_units(name: str) -> float:
    """The typical step the calibration fitted (its profile file's header says), else the default."""
    if name not in ("ideal", "hardware"):
        for line in open(name, encoding="utf-8"):
            if line.startswith("#   step_units = "):
                return float(line.split("=")[1].split()[0])
    return Recording().step_units


def verdict(sim: float, lo: float, hi: float, med: float) -> str:
    if not math.isfinite(sim):
        return "n/a"
    if lo <= sim <= hi:
        return "in range"
    if med != 0 and med * sim > 0 and max(sim / med, med / sim) <= 1.5:
        return "x1.5"
    return f"off x{sim / med:.2f}" if med else "off"


def chosen(folder: str, n: int, seed: int) -> tuple[dict[str, list[np.ndarray]], dict[str, dict[str, float]]]:
    """({sim object: the chosen episodes' controls}, {reference object: the statistics of those
    same episodes of the data}): n episodes of each reference object, drawn with ``seed``."""
    plans, real = {}, {}
    for f in reference_files(folder):
        eps = reference_plans(f)
        ids = np.sort(np.random.default_rng(seed).choice(sorted(eps), size=min(n, len(eps)), replace=False))
        plans[REPLAY_OBJECTS.get(f.stem, f.stem)] = [eps[int(i)] for i in ids]
        data = read_reference(f)
        keep = np.isin(data.ep, ids)
        sub = Series(data.u[keep], data.z0[keep], data.z1[keep], data.ep[keep], None if data.t is None else data.t[keep],
                     ends={int(e): data.ends.get(int(e), "ok") for e in ids}, name=f.stem)
        # per the whole file's typical step: a few episodes' own median step can be another size
        real[f.stem] = hand_stats(sub, step=typical_step(data.u))
    return plans, real


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--real-data", required=True, help="the reference folder (*.npz)")
    ap.add_argument("--profiles", default="ideal,hardware,configs/profiles/realhand.yaml")
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--seed", type=int, default=1, help="the plans' and plants' seed (the calibration used 0)")
    ap.add_argument("--replay", type=int, default=0, metavar="N",
                    help="replay N of each reference object's own episodes instead of the calibration's plans")
    ap.add_argument("--stats", nargs="*", default=list(REPORTED), help="the statistics to print")
    args = ap.parse_args()
    objects = reference_stats(args.real_data)
    real = median_of(objects)
    names = args.profiles.split(",")
    plans, subset = chosen(args.real_data, args.replay, args.seed) if args.replay else (None, {})
    # a replay's controls are in the reference's typical steps times the profile's: divided by that
    sims = {n: hand_stats(record(profile(n), Recording(steps=args.steps, seed=args.seed, step_units=step_units(n)),
                                 name=n, plans=plans), step=step_units(n) if plans else None) for n in names}
    extra = ["replayed episodes, real (median)"] if subset else []
    head = f"| statistic | real objects ({', '.join(objects)}) | real median | " + " | ".join(extra + names) + " |"
    print(head)
    print("|" + "---|" * (3 + len(extra) + len(names)))
    sub = median_of(subset) if subset else {}
    for s in args.stats:
        vals = [o[s] for o in objects.values() if math.isfinite(o[s])]
        lo, hi = (min(vals), max(vals)) if vals else (math.nan, math.nan)
        cells = [f"{sub[s]:.3g}"] if subset else []
        cells += [f"{sims[n][s]:.3g} ({verdict(sims[n][s], lo, hi, real[s])})" for n in names]
        print(f"| {s} | {' / '.join(f'{v:.3g}' for v in vals)} | {real[s]:.3g} | " + " | ".join(cells) + " |")
    counts = [f"{o['reversals']:.0f}, {o['out_backs']:.0f}" for o in objects.values()]
    print(f"| reversals, out-and-backs (counts) | {' / '.join(counts)} | | "
          + " | ".join(f"{sims[n]['reversals']:.0f}, {sims[n]['out_backs']:.0f}" for n in names) + " |")
    if plans is not None:
        print(f"replayed: {args.replay} episodes of each reference object ({sum(map(len, plans.values()))} in all, "
              f"{sum(len(v) for e in plans.values() for v in e)} steps), seed {args.seed}; on "
              + ", ".join(f"{k} -> {v}" for k, v in REPLAY_OBJECTS.items())
              + "; sim steps per profile: " + ", ".join(f"{sims[n]['steps']:.0f}" for n in names))
    print(f"steps per object {args.steps}, seed {args.seed}; sim objects {', '.join(Recording().objects)}; "
          f"typical step (units): {', '.join(f'{step_units(n):.3g}' for n in names)}")


if __name__ == "__main__":
    main()
