"""Stop on a point against tracing a path: the same sessions, the same 10 points.

For each object and seed: a new session explores (20 actions) and traces the points in waypoints
mode (`selfid trace points10 --create`), then the same session traces them as a path
(`selfid trace points10 --mode path`: each point counts as reached within alpha and the MPC moves
on). Printed per profile and mode, over all points of all runs: the final error at each point
(waypoints: when recorded; path: at the step the point counted as reached), mean and max,
success rates under 0.5 and 1 mm, and MPC steps per point. The sessions stay in --out, so
`selfid report OUT --out OUT/report` gives the same table (waypoints.md) and more.

    .venv/bin/python benchmarks/waypoints.py [--profile ideal|hardware] [--objects a,b] [--seeds 0,1,2] [--jobs 2]
                                             [--out runs/waypoints] [--resume]
"""

from __future__ import annotations

import argparse
import shutil
import time
from pathlib import Path

from joblib import Parallel, delayed

OBJECTS = ["pill_bottle", "mustard_bottle", "apple", "orange_cube", "toy_airplane"]
PROFILES = {"ideal": None, "hardware": "configs/profiles/hardware.yaml"}
ROOT = Path(__file__).resolve().parent.parent


def cell(out: str, profile: str, obj: str, seed: int, trajectory: str, resume: bool) -> tuple[str, str, float]:
    """Waypoints mode on a new session, then path mode on the same one: (status, status, seconds).
    With ``resume`` a session whose two traces both ran to their end is kept as it is."""
    from threadpoolctl import threadpool_limits

    from selfid_cli.report.runs import load_run
    from selfid_cli.runs import plan as app
    session = Path(out) / profile / f"{obj}-s{seed}"
    logs = sorted((session / "runs").glob("*-trace.mcap")) if session.exists() else []
    if resume and len(logs) == 2:
        a, b = (load_run(p) for p in logs)
        if a is not None and b is not None and a.complete and b.complete:
            return a.status, b.status, 0.0
    if session.exists():
        shutil.rmtree(session)
    cfg = PROFILES[profile]
    cfg = str(ROOT / cfg) if cfg else None
    t0 = time.perf_counter()
    with threadpool_limits(1):
        a = app.trace(trajectory, str(session), object=obj, initial=20, config=cfg, seed=seed, create=True,
                      condition=profile)
        b = app.trace(trajectory, str(session), seed=seed, mode="path", condition=profile)
    return a.status, b.status, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", choices=list(PROFILES), default="ideal")
    ap.add_argument("--objects", default=",".join(OBJECTS))
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--trajectory", default="points10")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default="runs/waypoints")
    ap.add_argument("--resume", action="store_true", help="keep the sessions in --out whose two traces ran to their end")
    args = ap.parse_args()
    cells = [(o, int(s)) for o in args.objects.split(",") for s in args.seeds.split(",")]
    t0 = time.perf_counter()
    done = Parallel(n_jobs=args.jobs)(delayed(cell)(args.out, args.profile, o, s, args.trajectory, args.resume) for o, s in cells)
    wall = time.perf_counter() - t0
    from selfid_cli.report.runs import load_runs
    from selfid_cli.report.waypoints import waypoint_rows
    runs = load_runs([str(Path(args.out) / args.profile)])
    print(f"profile {args.profile}: {len(cells)} sessions ({args.objects}; seeds {args.seeds}), "
          f"trajectory {args.trajectory}, {wall:.0f} s wall, {args.jobs} jobs")
    for (obj, seed), (a, b, sec) in zip(cells, done):
        if a != "finished" or b != "finished":
            print(f"  {obj} seed {seed}: waypoints {a}, path {b} ({sec:.0f} s)")
    print(f"{'mode':10s} {'runs':>4s} {'fin':>4s} {'points':>7s} {'settled':>7s} {'mean mm':>8s} {'max mm':>7s} "
          f"{'true mean':>9s} {'<0.5 mm':>8s} {'<1 mm':>6s} {'steps/pt':>8s} {'max':>4s}")
    for r in waypoint_rows(runs, [0.5, 1.0]):
        true = "-" if r["error_true_mean_mm"] is None else f"{r['error_true_mean_mm']:.3f}"
        settled = str(r["settled"]) if r["mode"] == "waypoints" else "-"
        print(f"{r['mode']:10s} {r['runs']:4d} {r['finished']:4d} {r['points']:3d}/{r['points_planned']:<3d} "
              f"{settled:>7s} {r['error_mean_mm']:8.3f} {r['error_max_mm']:7.3f} {true:>9s} "
              f"{100 * r['success_0.5mm']:7.0f}% {100 * r['success_1mm']:5.0f}% {r['steps_mean']:8.1f} {r['steps_max']:4d}")


if __name__ == "__main__":
    main()
