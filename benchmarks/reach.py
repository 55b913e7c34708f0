"""The reachable POM region of each shipped object, as `selfid plant check` scans it, printed as
the ``reach_mm`` line of its file in configs/objects/ (what `selfid trace` checks trajectories
against, with sim.grasp.reach_fraction of it allowed).

    .venv/bin/python benchmarks/reach.py [--jobs 2]
"""

from __future__ import annotations

import argparse

import numpy as np
from joblib import Parallel, delayed

from selfid_cli.cli.plantcheck import reach_line
from selfid_cli.experiments.plantcheck import scan_rays
from selfid_cli.plants.sim.config import load_sim_config
from selfid_cli.plants.sim.objects import load_object
from selfid_cli.plants.sim.plant import SimPlant

OBJECTS = ["pill_bottle", "mustard_bottle", "apple", "orange_cube", "toy_airplane"]


def one(name: str) -> str:
    plant = SimPlant(load_sim_config(), load_object(name), seed=0)
    start, rays = scan_rays(plant, n_rays=24, step=1.0, max_steps=100)  # as `selfid plant check`
    ends = np.array([r.end - start for r in rays])
    return (f"# {name}: x {ends[:, 0].min():+.1f} .. {ends[:, 0].max():+.1f}, y {ends[:, 1].min():+.1f} .. "
            f"{ends[:, 1].max():+.1f} mm; ray ends {''.join(r.reason[0] for r in rays)}\n"
            f"reach_mm: {reach_line({'start_pom': start, 'rays': rays})}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    for line in Parallel(n_jobs=args.jobs)(delayed(one)(n) for n in OBJECTS):
        print(line)


if __name__ == "__main__":
    main()
