"""Quasi-static step time of the simulated Model O, per object.

For each object: 300 increments uniform in [-l, l]^2 from the start grasp, timed one by one
(``execute``: the servo model, physics until settled, the grasp check and the observation --
on the hardware profile the camera render and the tag tracker too). Baseline, measured in the
same run on the same states: the same settle rule with one Python call per physics step (no
chunking), as a first implementation would write it, with the ideal profile's observation.

    .venv/bin/python benchmarks/sim_step.py [--steps 300] [--objects a,b] [--profile ideal|hardware]
        [--config configs/profiles/realhand.yaml]   # any profile file (its sim settings)
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import mujoco
import numpy as np

from selfid_cli.plants.sim.config import load_sim_config
from selfid_cli.plants.sim.objects import load_object
from selfid_cli.plants.sim.plant import SimPlant

OBJECTS = ["pill_bottle", "mustard_bottle", "apple", "orange_cube", "toy_airplane"]


def settle_per_step(plant: SimPlant) -> int:
    """The baseline settle: one mj_step call per physics step."""
    ph = plant.cfg.physics
    m, d = plant.model, plant.data
    n = 0
    while n < ph.max_settle_steps:
        mujoco.mj_step(m, d)
        n += 1
        if n % ph.settle_chunk == 0 and np.max(np.abs(d.qvel)) < ph.settle_velocity:
            break
    return n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--l", type=float, default=2.0, help="exploration range l (action units)")
    ap.add_argument("--objects", default=",".join(OBJECTS))
    ap.add_argument("--profile", choices=("ideal", "hardware"), default="ideal")
    ap.add_argument("--config", default=None, help="a profile file: its sim settings (instead of --profile)")
    args = ap.parse_args()
    if args.config:
        from selfid_cli.config.run import load_run_config
        cfg = load_run_config(args.config).plant
        print(f"config {args.config} (profile {cfg.profile}, stepping {cfg.stepping.mode})")
    else:
        cfg = dataclasses.replace(load_sim_config(), profile=args.profile)
        print(f"profile {args.profile}")
    print(f"{'object':15s} {'median ms':>9s} {'p90 ms':>7s} {'max ms':>7s} {'phys steps':>10s} "
          f"{'us/mj_step':>10s} {'baseline ms':>11s} {'ratio':>6s}")
    all_t = []
    for name in args.objects.split(","):
        plant = SimPlant(cfg, load_object(name), seed=0)
        us = np.random.default_rng(0).uniform(-args.l, args.l, size=(args.steps, 2))
        start = plant.snapshot()
        times, nsteps = [], []
        for u in us:
            t0 = time.perf_counter()
            plant.execute(u)
            times.append(time.perf_counter() - t0)
            nsteps.append(plant.last_settle_steps)
        # baseline on the same increments from the same start
        plant.restore(start)
        base = []
        for u in us:
            plant._targets = np.clip(plant._targets + u, *plant.bounds())
            plant._apply_targets()
            t0 = time.perf_counter()
            settle_per_step(plant)
            plant.touching()
            base.append(time.perf_counter() - t0)
        t = np.array(times) * 1e3
        all_t.extend(t)
        per = np.sum(times) / np.sum(nsteps) * 1e6
        print(f"{name:15s} {np.median(t):9.2f} {np.percentile(t, 90):7.2f} {t.max():7.2f} {np.median(nsteps):10.0f} "
              f"{per:10.1f} {np.median(base) * 1e3:11.2f} {np.median(base) / np.median(times):6.2f}")
    print(f"{'all':15s} {np.median(all_t):9.2f} {np.percentile(all_t, 90):7.2f} {np.max(all_t):7.2f}")


if __name__ == "__main__":
    main()
