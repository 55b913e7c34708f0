"""Would the hardware plant's tag-motion check stop runs where the tag did move with the servos,
and how soon does it stop a run whose tag has frozen? Replayed on simulated logs through the
plant's own ``MotionWatch`` (plants/hardware/motion.py): the tag is fixed to the object in the
simulator, so every stop of a log as it is is a false one.

The floor of each log is the one the tracker would measure (``NoiseFloor``): 4 standard
deviations of the difference of two observations, from the log's own observation noise
(z - z_true, median absolute deviation), at least tracker.min_motion_mm; or ``--floor`` mm.

Per variant: the runs the shipped settings would stop (false stops), the margins (the longest
path while the tag had not yet moved, and the longest run of still actions that should have
moved it: median / p99 / max over runs), and, with the tag frozen in the middle of the
exploration (``explore``) or of the tracking after it (``trace``): held at its true position
there, the log's own observation noise on top, how many of those runs it stops and how many
actions after the freeze (median / max). The actions after the freeze are the logged ones (open
loop: an MPC that saw a frozen tag would push harder, which only stops it sooner).

    .venv/bin/python benchmarks/motion_check.py runs/hw_motion_replay [more folders] [--floor MM]
"""

from __future__ import annotations

import argparse
import glob
import os

import numpy as np

from selfid_cli.logs.writer import read_log
from selfid_cli.plants.hardware.config import TrackerConfig
from selfid_cli.plants.hardware.motion import MotionWatch


def steps(path: str):
    """(variant, applied (n, 2) units, POM (n + 1, 2) and true POM (n + 1, 2) mm, before the first
    action and after each, the phase of each action) or None."""
    try:
        d = read_log(path)
    except Exception:
        return None
    obs = {o["t"]: o for o in d.get("observation", [])}
    ctl = sorted(d.get("control", []), key=lambda c: c["t"])
    if not ctl or 0 not in obs or not d.get("run") or not d.get("summary"):
        return None  # no actions, or a run cut short (no summary)
    if d["summary"][0].get("status") == "interrupted":
        return None
    applied, z, true, phase = [], [obs[0]["z_mm"][:2]], [obs[0]["z_true_mm"][:2]], []
    for c in ctl:
        if c["t"] + 1 not in obs:
            break
        applied.append(c["applied"])
        z.append(obs[c["t"] + 1]["z_mm"][:2])
        true.append(obs[c["t"] + 1]["z_true_mm"][:2])
        phase.append(c.get("phase", ""))
    return (str(d["run"][0].get("variant")), np.asarray(applied, dtype=float).reshape(-1, 2),
            np.asarray(z, dtype=float), np.asarray(true, dtype=float), phase, d["summary"][0].get("status"))


def log_floor(z: np.ndarray, true: np.ndarray, min_mm: float) -> float:
    """The floor the tracker would find: 4 x the standard deviation of the difference of two
    observations (robust: 1.4826 x MAD of the observation error), at least min_mm."""
    err = (z - true).ravel()
    sd = 1.4826 * float(np.median(np.abs(err - np.median(err))))
    return max(min_mm, 4.0 * sd * np.sqrt(2.0))


def replay(applied, z, floor: float, path_units: float, still_actions: int) -> tuple[int | None, float, int, int]:
    """(the action after which the watch stops the run, or None; the longest path before the
    tag's first motion, units; the longest run of still actions that should have moved it; the
    observation after the first action of the run it stopped on)."""
    w = MotionWatch(path_units, still_actions)
    w.see(z[0], floor)
    path, streak = 0.0, 0
    for i, a in enumerate(applied):
        w.moved(a)
        problem = w.see(z[i + 1], floor)
        path, streak = max(path, w.path or 0.0), max(streak, w.streak)
        if problem is not None:
            return i, path, streak, w.streak_from if w.streak else 1
    return None, path, streak, 0


def frozen(z: np.ndarray, true: np.ndarray, k: int) -> np.ndarray:
    """The POM as if the tag froze after action k: its true position then, plus the log's noise."""
    out = z.copy()
    out[k + 1:] = true[k] + (z[k + 1:] - true[k + 1:])
    return out


def stats(x: list[float]) -> str:
    a = np.asarray(x, dtype=float)
    return f"{np.median(a):.2f} / {np.percentile(a, 99):.2f} / {a.max():.2f}"


def caught(after: list[int | None], n: int) -> str:
    got = [x for x in after if x is not None]
    return f"{len(got)} of {n}, " + (f"{np.median(got):.0f} / {max(got)}" if got else "-")


def main() -> None:
    tc = TrackerConfig()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--floor", type=float, default=None, help="mm (default: each log's own, as the tracker measures)")
    args = ap.parse_args()
    p_units, s_actions = tc.motion_check_units, tc.motion_check_actions
    logs = sorted(p for f in args.folders for p in glob.glob(os.path.join(f, "**", "*.mcap"), recursive=True))
    rows: dict[str, dict[str, list]] = {}
    floors = []
    for log in logs:
        s = steps(log)
        if s is None or len(s[1]) < 8:
            continue
        variant, applied, z, true, phase, status = s
        floor = args.floor if args.floor is not None else log_floor(z, true, tc.min_motion_mm)
        floors.append(floor)
        r = rows.setdefault(variant, {"stop": [], "pinned": [], "path": [], "streak": [], "explore": [], "trace": []})
        at, path, streak, since = replay(applied, z, floor, p_units, s_actions)
        if at is not None:
            # did the object itself move meanwhile (the true POM, step to step)? then the stop is a false one;
            # else the object was pinned or not held (the tag, fixed to it, rightly did not move)
            moved = float(np.linalg.norm(np.diff(true[since - 1:at + 2], axis=0), axis=1).max())
            (r["stop"] if moved >= floor else r["pinned"]).append(status)
        _, path, streak, _ = replay(applied, z, floor, 0.0, 0)  # uncensored margins
        r["path"].append(path)
        r["streak"].append(streak)
        n_explore = sum(p == "explore" for p in phase)
        for name, k in (("explore", n_explore // 2), ("trace", n_explore + (len(applied) - n_explore) // 2)):
            if name == "trace" and len(applied) - n_explore < 8:
                continue
            at_f, _, _, _ = replay(applied, frozen(z, true, k), floor, p_units, s_actions)
            r[name].append(None if at_f is None or at_f <= k else at_f - k)
    if not rows:
        raise SystemExit("no logs with actions under the folders given")
    print(f"{len(logs)} logs; floor {np.median(floors):.3f} mm median ({min(floors):.3f}-{max(floors):.3f}); "
          f"path rule {p_units:g} units, still-action rule {s_actions} actions")
    print("margins: median / p99 / max over runs; frozen tag: runs stopped, actions after the freeze (median / max)")
    print("false stops: the object itself moved during the still actions; pinned: it did not (the stop was right),")
    print("  with how many of those runs finished as logged")
    print(f"{'variant':9s} {'runs':>5s} {'false (fin.)':>11s} {'pinned (fin.)':>13s}  {'path margin':>19s}  "
          f"{'still margin':>19s}  {'frozen in explore':>22s}  {'frozen in trace':>22s}")
    for variant, r in sorted(rows.items()):
        n = len(r["path"])
        pinned = f"{len(r['pinned'])} ({sum(s == 'finished' for s in r['pinned'])})"
        false = f"{len(r['stop'])} ({sum(s == 'finished' for s in r['stop'])})"
        print(f"{variant:9s} {n:5d} {false:>11s} {pinned:>13s}  {stats(r['path']):>19s}  "
              f"{stats(r['streak']):>19s}  {caught(r['explore'], len(r['explore'])):>22s}  "
              f"{caught(r['trace'], len(r['trace'])):>22s}")


if __name__ == "__main__":
    main()
