"""The measured POM against the true one, on the ideal and the hardware profile, per object.

At rest: 30 observations without moving (the frame-to-frame spread). Over poses: after each of
60 random increments in [-l, l]^2, one observation (the error's spread and mean over poses,
which includes the pose-dependent bias of the tracker); on the hardware profile also the share of
camera frames in which the tracker found no tag. Positions in the camera frame (x, y), mm.

    .venv/bin/python benchmarks/pom_noise.py [--objects a,b] [--poses 60]
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from selfid_cli.experiments import plantcheck as pc
from selfid_cli.plants.sim.config import load_sim_config
from selfid_cli.plants.sim.objects import load_object
from selfid_cli.plants.sim.plant import SimPlant

OBJECTS = ["pill_bottle", "mustard_bottle", "apple", "orange_cube", "toy_airplane"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", default=",".join(OBJECTS))
    ap.add_argument("--poses", type=int, default=60)
    args = ap.parse_args()
    base = load_sim_config()
    print(f"{'profile':8s} {'object':15s} {'rest std x/y (mm)':>18s} {'poses std x/y':>14s} {'poses mean x/y':>15s} "
          f"{'failed frames':>13s}")
    for profile in ("ideal", "hardware"):
        cfg = dataclasses.replace(base, profile=profile)
        for name in args.objects.split(","):
            plant = SimPlant(cfg, load_object(name), seed=0, session_seed=0)
            rest = pc.measure_at_rest(plant, 30)
            f0 = plant.status().detail
            err = []
            rng = np.random.default_rng(0)
            for _ in range(args.poses):
                u = rng.uniform(-2.0, 2.0, 2)
                obs = plant.execute(u)
                err.append((obs.z - obs.z_true)[:2])
                plant.execute(-u)  # stay near the start grasp
            e = np.array(err)
            f1 = plant.status().detail
            failed = "-"
            if "camera_frames" in f1:
                frames = f1["camera_frames"] - f0["camera_frames"]
                failed = f"{100 * (1 - (f1['camera_sightings'] - f0['camera_sightings']) / frames):.1f} %"
            print(f"{profile:8s} {name:15s} {rest.spread_mm[0]:8.3f} / {rest.spread_mm[1]:.3f} "
                  f"{e[:, 0].std():6.3f} / {e[:, 1].std():.3f} {e[:, 0].mean():+7.3f} / {e[:, 1].mean():+.3f} {failed:>13s}")


if __name__ == "__main__":
    main()
