"""Do the exploratory actions move the object? The share of them that move it by more than the
noise floor, per profile and exploratory design (issue 22, item 5).

For each profile, object and seed: the plant's noise floor at rest (sigma per axis from 12
observations without acting, the mean of x and y), then the random initial actions of one
explore (d of them: 30 initial actions = 23 random + 7 by Eq. 5, whose choice does not depend on
the design) as a design draws them with the algorithm's own functions, executed one by one; an
action moves the object when its measured POM step exceeds 3 sqrt(2) sigma (the threshold of
selfid_cli/calibrate/stats.py: pure noise exceeds it on 1.1 % of steps). Also printed: the
median motion out (first of a mirrored pair) and back (its second).

    .venv/bin/python benchmarks/explore_motion.py [--profiles ideal,hardware,configs/profiles/realhand.yaml]
        [--objects pill_bottle,...] [--seeds 3] [--d 23] [--l 2]
"""

from __future__ import annotations

import argparse

import numpy as np

from selfid_cli.config.run import load_run_config
from selfid_cli.core.exploration import random_controls, tour_controls
from selfid_cli.core.plant import PlantFault
from selfid_cli.plants.sim.config import load_sim_config
from selfid_cli.plants.sim.objects import load_object
from selfid_cli.plants.sim.plant import SimPlant

OBJECTS = ["pill_bottle", "mustard_bottle", "apple", "orange_cube", "toy_airplane"]
DESIGNS = {"random (mirrored pairs, the default)": lambda rng, d, l: random_controls(rng, d, l, 2, mirrored=True),
           "tour (4 pairs)": lambda rng, d, l: tour_controls(rng, d, l, 2, 4)}


def profile(name: str):
    if name in ("ideal", "hardware"):
        import dataclasses
        return dataclasses.replace(load_sim_config(), profile=name)
    return load_run_config(name).plant


def one(cfg, obj: str, seed: int, design, d: int, l: float) -> tuple[list[bool], list[float], list[float]]:
    plant = SimPlant(cfg, load_object(obj), seed=seed, session_seed=seed)
    rest = np.array([plant.observe().z[:2] for _ in range(12)])
    sigma = float(rest.std(axis=0, ddof=1).mean())
    thr = 3.0 * np.sqrt(2.0) * sigma
    z = plant.observe().z[:2]
    moved, out, back = [], [], []
    for i, u in enumerate(design(np.random.default_rng(seed), d, l)):
        try:
            z1 = plant.execute(u).z[:2]
        except PlantFault:
            break
        step = float(np.linalg.norm(z1 - z))
        moved.append(step > thr)
        (out if i % 2 == 0 else back).append(step)
        z = z1
    return moved, out, back


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profiles", default="ideal,hardware")
    ap.add_argument("--objects", default=",".join(OBJECTS))
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--d", type=int, default=23)
    ap.add_argument("--l", type=float, default=2.0)
    args = ap.parse_args()
    print(f"{'profile':38s} {'design':38s} {'moving':>7s} {'per object':>30s} {'out mm':>7s} {'back mm':>7s}")
    for name in args.profiles.split(","):
        cfg = profile(name)
        for label, design in DESIGNS.items():
            fracs, outs, backs, total = [], [], [], []
            for obj in args.objects.split(","):
                per = []
                for seed in range(args.seeds):
                    moved, out, back = one(cfg, obj, seed, design, args.d, args.l)
                    per += moved
                    outs += out
                    backs += back
                total += per
                fracs.append(np.mean(per) if per else float("nan"))
            print(f"{name:38s} {label:38s} {np.mean(total):7.2f} {' '.join(f'{f:.2f}' for f in fracs):>30s} "
                  f"{np.median(outs):7.3f} {np.median(backs):7.3f}", flush=True)


if __name__ == "__main__":
    main()
