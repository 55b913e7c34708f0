"""The hand statistics of the reference real-hand data beside the simulated profiles', recorded
like with like: the calibration's plans (selfid_cli/calibrate/rollout.py) under the reference's
fixed 10 Hz stepping, on the three objects closest to the reference's. A statistic passes when
it is within a factor 1.5 of the real median or inside the real objects' range.

Data: the reference folder (Azulay, Ben-David, Sintov, RA-L 2022; osheraz/haptic_pose_estimation),
read from where it is, never copied.

    .venv/bin/python benchmarks/realhand_stats.py --real-data ../shared/reference/realhand \\
        [--profiles ideal,hardware,configs/profiles/realhand.yaml] [--steps 400] [--seed 1]
"""

from __future__ import annotations

import argparse
import dataclasses
import math

from selfid_cli.calibrate.fit import REPORTED
from selfid_cli.calibrate.handstats import median_of, reference_stats
from selfid_cli.calibrate.rollout import Recording, record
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--real-data", required=True, help="the reference folder (*.npz)")
    ap.add_argument("--profiles", default="ideal,hardware,configs/profiles/realhand.yaml")
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--seed", type=int, default=1, help="the plans' and plants' seed (the calibration used 0)")
    args = ap.parse_args()
    objects = reference_stats(args.real_data)
    real = median_of(objects)
    names = args.profiles.split(",")
    sims = {n: hand_stats(record(profile(n), Recording(steps=args.steps, seed=args.seed, step_units=step_units(n)), name=n))
            for n in names}
    head = f"| statistic | real objects ({', '.join(objects)}) | real median | " + " | ".join(names) + " |"
    print(head)
    print("|" + "---|" * (3 + len(names)))
    for s in REPORTED:
        vals = [o[s] for o in objects.values() if math.isfinite(o[s])]
        lo, hi = (min(vals), max(vals)) if vals else (math.nan, math.nan)
        cells = [f"{sims[n][s]:.3g} ({verdict(sims[n][s], lo, hi, real[s])})" for n in names]
        print(f"| {s} | {' / '.join(f'{v:.3g}' for v in vals)} | {real[s]:.3g} | " + " | ".join(cells) + " |")
    counts = [f"{o['reversals']:.0f}, {o['out_backs']:.0f}" for o in objects.values()]
    print(f"| reversals, out-and-backs (counts) | {' / '.join(counts)} | | "
          + " | ".join(f"{sims[n]['reversals']:.0f}, {sims[n]['out_backs']:.0f}" for n in names) + " |")
    print(f"steps per object {args.steps}, seed {args.seed}; sim objects {', '.join(Recording().objects)}; "
          f"typical step (units): {', '.join(f'{step_units(n):.3g}' for n in names)}")


if __name__ == "__main__":
    main()
