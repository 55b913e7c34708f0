"""The floor under Eq. 7 on a sweep's traces: the error of a POM that moves perfectly along each
trace's reference, beside the controllers' own errors on the same traces (issue 23, item 4).

For every finished trace of the sweep folders given: its reference (the logged start and
keypoints), its waypoints (loop.waypoint_spacing, as the loop makes them) and its controller's
pace (the mean length of its MPC steps, measured POM). A perfect follower starts on the reference
and advances along it by exactly that pace each step; Eq. 7 (the distance to the nearest waypoint
of the segment it is on) is taken at each step on

* ``spacing``: the follower's true position: what the waypoint spacing alone costs;
* ``+ noise``: that position plus the trace's own sensing error (the measured POM minus the true
  one at each of its steps, drawn with replacement, ``--draws`` times): the floor of the
  measured error, which is what the comparison reports.

Printed per condition (a row per sweep condition and initial actions): the controller's mean
error (Eq. 7 as logged, finished traces), the two floors, and the share of the controller's
error that lies above the noise floor.

    .venv/bin/python benchmarks/eq7_floor.py runs/peers_gen runs/peers_gen_realhand
"""

from __future__ import annotations

import argparse

import numpy as np

from selfid_cli.core.records import Phase
from selfid_cli.core.trajectory import segment_waypoints
from selfid_cli.report.runs import Run, load_runs


def follower(start: np.ndarray, keypoints: np.ndarray, pace: float, spacing: float,
             rng: np.random.Generator) -> tuple[np.ndarray, list[np.ndarray]]:
    """Positions (n, 2) of a POM advancing ``pace`` mm a step along start -> keypoints, and the
    waypoints W of the segment each position is on. Each segment's steps start at a random phase
    (a pace that happens to equal the spacing would otherwise land on every waypoint)."""
    corners = np.vstack([start, keypoints])
    pos, Ws = [], []
    for a, b in zip(corners[:-1], corners[1:]):
        W = segment_waypoints(a, b, spacing)
        length = float(np.linalg.norm(b - a))
        n = max(1, int(np.ceil(length / pace)))
        for s in np.minimum(np.arange(n) + rng.uniform(), n) * (length / n):
            pos.append(a + (b - a) * s / max(length, 1e-12))
            Ws.append(W)
    return np.array(pos), Ws


def floors(r: Run, draws: int, rng: np.random.Generator) -> tuple[float, float, float, float] | None:
    """(pace, the spacing floor, the spacing + sensing floor, the mean sensing error |z - z_true|), mm."""
    if r.keypoints is None or r.start is None:
        return None
    mpc = [i for i, p in enumerate(r.phases) if p == Phase.MPC]
    if not mpc:
        return None
    steps = np.linalg.norm(r.z[np.array(mpc) + 1] - r.z[np.array(mpc)], axis=1)
    pace = float(np.mean(steps))
    spacing = float(r.settings.get("algorithm.loop.waypoint_spacing", 0.25))
    pos, Ws = follower(np.asarray(r.start)[:2], np.asarray(r.keypoints)[:, :2], pace, spacing, rng)
    plain = np.mean([np.min(np.linalg.norm(W - p, axis=1)) for p, W in zip(pos, Ws)])
    nan = float("nan")
    if r.z_true is None:
        return pace, float(plain), nan, nan
    resid = (r.z - r.z_true)[:, :2]
    resid = resid[np.all(np.isfinite(resid), axis=1)]
    if not len(resid):
        return pace, float(plain), nan, nan
    noisy = []
    for _ in range(draws):
        e = resid[rng.integers(0, len(resid), len(pos))]
        noisy.append(np.mean([np.min(np.linalg.norm(W - (p + d), axis=1)) for p, d, W in zip(pos, e, Ws)]))
    return pace, float(plain), float(np.mean(noisy)), float(np.mean(np.linalg.norm(resid, axis=1)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweeps", nargs="+", help="sweep folders (e.g. runs/peers_gen)")
    ap.add_argument("--draws", type=int, default=5, help="noise draws per trace")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    print("| sweep, condition, initial | finished traces | controller's mean error (mm) | its pace (mm a step) | "
          "sensing error alone (mm) | floor: spacing (mm) | floor: spacing + sensing (mm) | controller / floor | "
          "controller's error above the floor (mm) |")
    print("|" + "---|" * 9)
    for folder in args.sweeps:
        groups: dict[str, list[Run]] = {}
        for r in load_runs([folder]):
            if r.command != "explore" and r.finished:
                groups.setdefault(f"{folder}, {r.info.condition if r.info else ''}, {r.initial}", []).append(r)
        for name, runs in sorted(groups.items()):
            got = [(r.error_mean(), floors(r, args.draws, rng)) for r in runs]
            got = [(m, f) for m, f in got if m is not None and f is not None]
            if not got:
                continue
            mean = float(np.mean([m for m, _ in got]))
            pace, plain, noisy, sense = (float(np.nanmean([f[k] for _, f in got])) for k in range(4))
            print(f"| {name} | {len(got)} | {mean:.3f} | {pace:.3f} | {sense:.3f} | {plain:.3f} | {noisy:.3f} | "
                  f"{mean / noisy:.2f} | {mean - noisy:.3f} |")


if __name__ == "__main__":
    main()
