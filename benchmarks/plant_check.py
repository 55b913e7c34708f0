"""`selfid plant check` on all five shipped objects, as one table.

Per object: a random walk of 300 increments uniform in [-l, l]^2 (l = 2 action units, the
default exploration range) from the start grasp; the workspace scan's largest box around the start POM
(the shipped trajectories need 10.0 x 8.9 mm with 1 mm to spare); that box's corners and edge
midpoints reached in closed loop; the Jacobian change between the centre and those points.
Several seeds of the random walk can be given to see how often the grasp holds.

    .venv/bin/python benchmarks/plant_check.py [--seeds 0,1,2] [--jobs 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from joblib import Parallel, delayed

from selfid_cli.cli.plantcheck import check, required_box
from selfid_cli.experiments.plantcheck import random_walk
from selfid_cli.plants.sim.config import load_sim_config
from selfid_cli.plants.sim.objects import load_object
from selfid_cli.plants.sim.plant import SimPlant

OBJECTS = ["pill_bottle", "mustard_bottle", "apple", "orange_cube", "toy_airplane"]


def one(name: str, seeds: list[int]) -> dict:
    cfg = load_sim_config()
    t0 = time.perf_counter()
    plant = SimPlant(cfg, load_object(name), seed=0)
    res = check(plant, 300, 24, True, 2.0, seeds[0])
    held = [res["walk"].held]
    for s in seeds[1:]:
        p = SimPlant(cfg, load_object(name), seed=0)
        held.append(random_walk(p, 300, 2.0, np.random.default_rng(s)).held)
    res["held"] = held
    res["width"] = load_object(name).width_mm()
    res["seconds"] = time.perf_counter() - t0
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    need = required_box()
    results = Parallel(n_jobs=args.jobs)(delayed(one)(n, seeds) for n in OBJECTS)
    print(f"trajectories need a box of {need[0]:.1f} x {need[1]:.1f} mm (1 mm to spare on every side)")
    print(f"{'object':15s} {'width':>5s} {'walk held':>9s} {'start F (N)':>12s} {'box (mm)':>12s} {'verified':>8s} "
          f"{'J change min/mean/max %':>24s} {'step ms':>7s}")
    for name, r in zip(OBJECTS, results):
        w, h = r["box_mm"]
        ch = [e["J_change"] for e in r["edges"] if e["J_change"] is not None]
        reached = sum(e["reached"] for e in r["edges"])
        print(f"{name:15s} {r['width']:5.0f} {sum(r['held']):>4d}/{len(r['held']):<4d} "
              f"{np.round(r['start_loads'], 0).astype(int).tolist()!s:>12s} {w:5.1f} x {h:4.1f} {reached:>4d}/{len(r['edges']):<3d} "
              f"{min(ch) * 100:8.0f} {np.mean(ch) * 100:6.0f} {max(ch) * 100:6.0f}   "
              f"{np.median(r['walk'].step_times_s) * 1e3:7.2f}")


if __name__ == "__main__":
    main()
