"""Would the hardware plant's tag-motion check stop runs where the tag did move with the servos,
and how soon does it stop a run whose tag has come loose? Replayed on simulated logs through the
plant's own ``MotionWatch`` (plants/hardware/plant.py): the tag is fixed to the object in the
simulator, so every stop of a log as it is is a false one.

Two settings of the watch, the floor being ``--floor`` (tracker.min_motion_mm; a real tracker
raises it to 4 standard deviations of its measured noise if that is larger):

* ``before``: the path rule alone at 6 units (``motion_check_units`` as it was: the applied
  control motion from the run's first observation until the tag first moves), no net rule;
* ``now``: the shipped defaults, the path rule at ``motion_check_units`` and the net rule at
  ``motion_check_net_units`` (the targets may not get that far from where they were when the
  tag last moved while it has not moved since, all through the run).

Per variant and setting: the runs it would stop (false stops), the margins (the longest path
while the tag had not yet moved, and the farthest net motion with the tag within the floor of
where it last moved: medians, p99, max, over runs), and, with each log's tag frozen from the
middle of the run on (the POM held there, plus the log's own step-to-step jitter), how many of
those runs it stops and after how many actions.

    .venv/bin/python benchmarks/motion_check.py runs/hw_exp1 runs/hw_exp2 ... [--floor 0.05]
"""

from __future__ import annotations

import argparse
import glob
import os

import numpy as np

from selfid_cli.logs.writer import read_log
from selfid_cli.plants.hardware.config import TrackerConfig
from selfid_cli.plants.hardware.plant import MotionWatch


def steps(path: str) -> tuple[str, np.ndarray, np.ndarray, np.ndarray] | None:
    """(variant, applied (n, 2) and targets (n + 1, 2) in action units, POM (n + 1, 2) mm: before
    the first action and after each)."""
    try:
        d = read_log(path)
    except Exception:
        return None
    obs = {o["t"]: o["z_mm"][:2] for o in d.get("observation", [])}
    ctl = sorted(d.get("control", []), key=lambda c: c["t"])
    if not ctl or 0 not in obs or not d.get("run"):
        return None
    applied, targets, z = [], [np.asarray(ctl[0]["targets"]) - np.asarray(ctl[0]["applied"])], [obs[0]]
    for c in ctl:
        if c["t"] + 1 not in obs:
            break
        applied.append(c["applied"])
        targets.append(c["targets"])
        z.append(obs[c["t"] + 1])
    return (str(d["run"][0].get("variant")), np.asarray(applied, dtype=float).reshape(-1, 2),
            np.asarray(targets, dtype=float), np.asarray(z, dtype=float))


def replay(applied, targets, z, floor: float, path_units: float, net_units: float) -> tuple[int | None, float, float]:
    """(the action after which the watch stops the run, or None; the longest path and the
    farthest net motion it saw with the tag not moving, action units)."""
    w = MotionWatch(path_units, net_units)
    w.see(z[0], targets[0], floor)
    path = net = 0.0
    for i, a in enumerate(applied):
        w.moved(a)
        problem = w.see(z[i + 1], targets[i + 1], floor)
        path, net = max(path, w.path or 0.0), max(net, w.net or 0.0)
        if problem is not None:
            return i, path, net
    return None, path, net


def frozen(z: np.ndarray, k: int, floor: float, rng: np.random.Generator) -> np.ndarray:
    """The POM as if the tag came loose after action k: held there, with the log's own jitter."""
    jitter = np.diff(z, axis=0)
    jitter = jitter[np.linalg.norm(jitter, axis=1) < floor / 2]
    sd = float(jitter.std()) if len(jitter) > 1 else 0.0
    out = z.copy()
    out[k + 1:] = z[k] + rng.normal(0.0, sd, out[k + 1:].shape)
    return out


def stats(x: list[float]) -> str:
    a = np.asarray(x)
    return f"{np.median(a):.2f} / {np.percentile(a, 99):.2f} / {a.max():.2f}"


def main() -> None:
    tc = TrackerConfig()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--floor", type=float, default=tc.min_motion_mm, help="mm (tracker.min_motion_mm)")
    args = ap.parse_args()
    settings = {"before": (6.0, 0.0), "now": (tc.motion_check_units, tc.motion_check_net_units)}
    logs = sorted(p for f in args.folders for p in glob.glob(os.path.join(f, "**", "*.mcap"), recursive=True))
    rng = np.random.default_rng(0)
    rows: dict[tuple[str, str], dict[str, list]] = {}
    for log in logs:
        s = steps(log)
        if s is None or len(s[1]) < 4:
            continue
        variant, applied, targets, z = s
        k = len(applied) // 2
        loose = frozen(z, k, args.floor, rng)
        for name, (p_units, n_units) in settings.items():
            r = rows.setdefault((variant, name), {"stop": [], "path": [], "net": [], "loose": []})
            at, _, _ = replay(applied, targets, z, args.floor, p_units, n_units)
            _, path, net = replay(applied, targets, z, args.floor, 0.0, 0.0)  # uncensored margins
            at_loose, _, _ = replay(applied, targets, loose, args.floor, p_units, n_units)
            r["stop"].append(at is not None)
            r["path"].append(path)
            r["net"].append(net)
            r["loose"].append(None if at_loose is None or at_loose <= k else at_loose - k)
    if not rows:
        raise SystemExit("no logs with actions under the folders given")
    print(f"{len(logs)} logs; floor {args.floor:g} mm; before: path rule 6 units; now: path rule "
          f"{tc.motion_check_units:g}, net rule {tc.motion_check_net_units:g} units")
    print("margins: median / p99 / max over runs, action units")
    print(f"{'variant':9s} {'watch':7s} {'runs':>5s} {'false stops':>11s}  {'path margin':>19s}  {'net margin':>19s}"
          "  tag loose mid-run: stopped, actions after it (median / max)")
    for (variant, name), r in sorted(rows.items()):
        n = len(r["stop"])
        caught = [x for x in r["loose"] if x is not None]
        after = f"{np.median(caught):.0f} / {max(caught)}" if caught else "-"
        print(f"{variant:9s} {name:7s} {n:5d} {sum(r['stop']):11d}  {stats(r['path']):>19s}  {stats(r['net']):>19s}"
              f"  {len(caught)} of {n}, {after}")


if __name__ == "__main__":
    main()
