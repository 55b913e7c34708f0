"""Where a sweep's traces stop, and Eq. 7 recomputed at other waypoint spacings, from the logs alone.

    python scripts/trace_anatomy.py runs/realhand_exp1 [--filter paper-] [--initial 20]
    python scripts/trace_anatomy.py runs/spacing --spacing 0.25,1.5 [--json out.json]

For each group of cells (variant and condition, as the cell's name gives them) it prints:

* how its traces ended (finished, step budget, grasp weak or lost), and of the step-budget ends
  how many never adapted;
* the anatomy of a stall (the keypoint a step-budget trace did not reach, over its last 20 MPC
  steps): the distance still to go, split along the segment and across it; how often the nearest
  waypoint j* is the segment's last one; the horizon L; the MPC controls' size (|u|, action
  units) and the motion they made (|dz|, mm); the share of consecutive controls that reverse
  (cosine < 0); the largest Eq. 7 error against gamma;
* the dead zone as the MPC steps of all its traces show it: the median motion per step against
  the control's size, in bins of |u|;
* with ``--spacing``, Eq. 7 over every trace's MPC steps (finished traces, measured POM and true
  POM) recomputed with waypoints at each spacing, and the distance to the segment itself (the
  spacing's limit 0): the metric's floor apart from how the controller traced.

Reads only the MCAP logs (selfid_cli.logs.reader) and the cells' summary.json.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import statistics
import sys
from pathlib import Path

import numpy as np

from selfid_cli.core.trajectory import segment_waypoints
from selfid_cli.logs.reader import scan_log

BINS = (0.0, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, math.inf)
TAIL = 20  # MPC steps of the stalled keypoint looked at


def _group(name: str) -> str:
    """The cell's name without its object, trajectory, initial count and repeat."""
    return re.sub(r"-(pill_bottle|mustard_bottle|apple|orange_cube|toy_airplane)-(triangle|square|pi|spiral)"
                  r"-n\d+", "", re.sub(r"-r\d+$", "", name))


def read_trace(log: Path) -> dict | None:
    """One trace's MPC steps: keypoint index, z and z_true before and after, control, j*, L, eps."""
    by = scan_log(log).by_topic()
    started = [e for e in by.get("event", []) if e["kind"] == "trace_started"]
    if not started:
        return None
    info = by["run"][0]["info"]
    if not by.get("summary"):
        return None  # a trace still running (or killed): no summary yet
    summary = by["summary"][0]
    obs = {o["t"]: o for o in by.get("observation", [])}
    ctl = {c["t"]: c for c in by.get("control", []) if c["phase"] == "mpc"}
    plans = by.get("mpc/best", [])
    refs = by.get("reference", [])
    steps = []
    for n, r in enumerate(refs):
        t = r["t"]
        c = ctl.get(t - 1)
        if c is None or t - 1 not in obs or t not in obs:
            continue
        steps.append({
            "i": r["keypoint_index"], "j": r["j_star"], "eps": r["error_mm"], "gamma": r["gamma_mm"],
            "z0": np.array(obs[t - 1]["z_mm"][:2]), "z1": np.array(obs[t]["z_mm"][:2]),
            "zt": None if obs[t]["z_true_mm"] is None else np.array(obs[t]["z_true_mm"][:2]),
            "u": np.array(c["applied"]), "L": len(plans[n]["poses"]) - 1 if n < len(plans) else None,
        })
    events = by.get("event", [])
    return {"name": log.parent.parent.name, "status": summary.get("status", "?"),
            "adapt": summary.get("adapt_actions", 0), "spacing": info.get("waypoint_spacing", 0.25),
            "keypoints": np.array(started[0]["data"]["keypoints"])[:, :2],
            "start": np.array(started[0]["data"]["start"][:2]), "steps": steps,
            "updates": sum(1 for e in events if e["kind"] == "update_triggered")}


def _segment(tr: dict, i: int) -> tuple[np.ndarray, np.ndarray]:
    kp = tr["keypoints"]
    return (tr["start"] if i == 1 else kp[i - 2]), kp[i - 1]


def _eq7(z: np.ndarray, a: np.ndarray, b: np.ndarray, spacing: float) -> float:
    """Eq. 7 at ``spacing`` (0: the distance to the segment a-b itself)."""
    if spacing == 0:
        d = b - a
        s = float(np.clip(np.dot(z - a, d) / max(np.dot(d, d), 1e-12), 0.0, 1.0))
        return float(np.linalg.norm(z - (a + s * d)))
    W = segment_waypoints(a, b, spacing)
    return float(np.min(np.linalg.norm(W - z, axis=1)))


def stall(tr: dict) -> dict | None:
    """The last TAIL MPC steps of the keypoint a step-budget trace did not reach."""
    if tr["status"] != "step_budget" or not tr["steps"]:
        return None
    i = tr["steps"][-1]["i"]
    tail = [s for s in tr["steps"] if s["i"] == i][-TAIL:]
    a, b = _segment(tr, i)
    d = (b - a) / max(float(np.linalg.norm(b - a)), 1e-12)
    z = tail[-1]["z1"]
    rest = b - z
    along = float(np.dot(rest, d))
    M = len(segment_waypoints(a, b, tr["spacing"]))
    us = np.array([s["u"] for s in tail])
    W = segment_waypoints(a, b, tr["spacing"])
    near = [int(np.argmin(np.linalg.norm(W - s["z0"], axis=1))) for s in tail]  # j* the MPC saw (Eq. 6)
    aim0 = [float(np.linalg.norm(W[j] - s["z0"])) for j, s in zip(near, tail)]  # the first control's target, literal
    aim1 = [float(np.linalg.norm(W[min(j + 1, M - 1)] - s["z0"])) for j, s in zip(near, tail)]  # one waypoint ahead
    cos = [float(np.dot(p, q) / max(np.linalg.norm(p) * np.linalg.norm(q), 1e-12)) for p, q in zip(us[:-1], us[1:])]
    return {"to_go": float(np.linalg.norm(rest)), "along": along, "across": float(abs(d[0] * rest[1] - d[1] * rest[0])),
            "at_last": float(np.mean([s["j"] == M - 1 for s in tail])),
            "L": float(np.median([s["L"] for s in tail if s["L"] is not None])),
            "u": float(np.median(np.linalg.norm(us, axis=1))),
            "dz": float(np.median([np.linalg.norm(s["z1"] - s["z0"]) for s in tail])),
            "net": float(np.linalg.norm(tail[-1]["z1"] - tail[0]["z0"])),
            "advance": float(np.dot(tail[-1]["z1"] - tail[0]["z0"], d)) / len(tail),
            "reversals": float(np.mean([c < 0 for c in cos])) if cos else 0.0,
            "aim0": float(np.median(aim0)), "aim1": float(np.median(aim1)),
            "eps_max": max(s["eps"] for s in tail), "never_adapted": tr["updates"] == 0}


def _med(xs: list[float]) -> str:
    return f"{statistics.median(xs):.3g}" if xs else "-"


def report(traces: list[dict], spacings: list[float]) -> dict:
    out: dict = {}
    for g in sorted({_group(t["name"]) for t in traces}):
        ts = [t for t in traces if _group(t["name"]) == g]
        ends: dict[str, int] = {}
        for t in ts:
            ends[t["status"]] = ends.get(t["status"], 0) + 1
        st = [s for s in (stall(t) for t in ts) if s is not None]
        fin = [t for t in ts if t["status"] == "finished"]
        row: dict = {"traces": len(ts), "ends": ends, "adapt_mean": float(np.mean([t["adapt"] for t in ts])),
                     "error_finished": float(np.mean([np.mean([s["eps"] for s in t["steps"]]) for t in fin]))
                     if fin else None,
                     "mpc_steps_finished": float(np.mean([len(t["steps"]) for t in fin])) if fin else None}
        for key, sub in (("stall_never_adapted", [s for s in st if s["never_adapted"]]),
                         ("stall_adapted", [s for s in st if not s["never_adapted"]])):
            if sub:
                row[key] = {k: statistics.median([float(s[k]) for s in sub]) for k in sub[0] if k != "never_adapted"}
                row[key]["n"] = len(sub)
        steps = [s for t in ts for s in t["steps"]]
        u = np.array([np.linalg.norm(s["u"]) for s in steps])
        dz = np.array([np.linalg.norm(s["z1"] - s["z0"]) for s in steps])
        row["dead_zone"] = [(lo, hi, int(((u >= lo) & (u < hi)).sum()),
                             float(np.median(dz[(u >= lo) & (u < hi)])) if ((u >= lo) & (u < hi)).any() else None)
                            for lo, hi in zip(BINS[:-1], BINS[1:])]
        if spacings:
            row["eq7"] = {}
            for sp in spacings + [0.0]:
                e = [_eq7(s["z1"], *_segment(t, s["i"]), sp) for t in fin for s in t["steps"]]
                et = [_eq7(s["zt"], *_segment(t, s["i"]), sp) for t in fin for s in t["steps"] if s["zt"] is not None]
                per = [float(np.mean([_eq7(s["z1"], *_segment(t, s["i"]), sp) for s in t["steps"]])) for t in fin if t["steps"]]
                row["eq7"][sp] = {"steps": float(np.mean(e)) if e else None, "true": float(np.mean(et)) if et else None,
                                  "traces": float(np.mean(per)) if per else None}
            row["finished"] = len(fin)
            row["mpc_steps"] = float(np.mean([len(t["steps"]) for t in fin])) if fin else None
            row["logged_eq7"] = float(np.mean([np.mean([s["eps"] for s in t["steps"]]) for t in fin if t["steps"]])) \
                if fin else None
        out[g] = row
    return out


def show(out: dict) -> None:
    for g, row in out.items():
        print(f"== {g}: {row['traces']} traces, ends {row['ends']}")
        for key, what in (("stall_never_adapted", "never adapted"), ("stall_adapted", "adapted")):
            s = row.get(key)
            if not s:
                continue
            print(f"   step-budget ends that {what} (n={s['n']}), medians over the last {TAIL} MPC steps "
                  f"of the keypoint not reached: to go {s['to_go']:.2f} mm (along {s['along']:.2f}, across "
                  f"{s['across']:.2f}); j* the segment's last {100 * s['at_last']:.0f} %; L {s['L']:.0f}; |u| {s['u']:.3f} "
                  f"units; |dz| {s['dz']:.3f} mm a step, {s['net']:.2f} mm net over {TAIL}, "
                  f"{1000 * s['advance']:.0f} um a step along the segment; reversals "
                  f"{100 * s['reversals']:.0f} %; largest eps {s['eps_max']:.2f} mm; the first rollout control's "
                  f"target |w^j* - z| {s['aim0']:.3f} mm (one waypoint ahead {s['aim1']:.3f} mm)")
        print("   dead zone, MPC steps: |u| bin -> steps, median |dz| (mm): " + "; ".join(
            f"[{lo:g},{hi:g}) {n} {'-' if m is None else f'{m:.3f}'}" for lo, hi, n, m in row["dead_zone"] if n))
        if "eq7" in row:
            print(f"   finished {row['finished']}, MPC steps a finished trace {row['mpc_steps'] or 0:.0f}; logged Eq. 7 "
                  f"(trace means) {row['logged_eq7'] or float('nan'):.3f} mm; recomputed at spacing (trace means / "
                  "true POM, all steps): " + "; ".join(
                      f"{'segment' if sp == 0 else f'{sp:g} mm'} {v['traces'] or float('nan'):.3f} / "
                      f"{v['true'] or float('nan'):.3f}" for sp, v in row["eq7"].items()))


def _fmt(x: float | None, n: int = 3) -> str:
    return "-" if x is None else f"{x:.{n}f}"


def markdown(out: dict) -> None:
    """One table row a group: how its traces ended and what its never-adapted stalls look like."""
    print("| cells | finished | step budget (never adapted) | grasp weak or lost | mean error, finished (mm) "
          "| MPC steps a finished trace | adapting actions (mean) | stalls: still to go, along (mm) | |u| (units) "
          "| |dz| (mm) | advance (um a step) | reversals | largest eps (mm) | target of the first control (mm) |")
    print("|" + "---|" * 14)
    for g, row in out.items():
        e = row["ends"]
        s = row.get("stall_never_adapted")
        stall = "| - " * 7 if not s else (f"| {s['along']:.2f} | {s['u']:.2f} | {s['dz']:.3f} | {1000 * s['advance']:.0f} "
                                           f"| {100 * s['reversals']:.0f} % | {s['eps_max']:.2f} | {s['aim0']:.2f} ")
        print(f"| {g} | {e.get('finished', 0)}/{row['traces']} | {e.get('step_budget', 0)} "
              f"({0 if not s else s['n']}) | {e.get('grasp_weak', 0) + e.get('grasp_lost', 0)} "
              f"| {_fmt(row['error_finished'])} | {_fmt(row['mpc_steps_finished'], 0)} | {row['adapt_mean']:.1f} {stall}|")


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweeps", nargs="+", help="sweep folders (their cells/ are read)")
    ap.add_argument("--filter", default="", help="only cells whose name contains this")
    ap.add_argument("--initial", type=int, default=None, help="only cells with this many initial actions")
    ap.add_argument("--spacing", default="", help="recompute Eq. 7 at these spacings, mm (comma-separated)")
    ap.add_argument("--json", default=None, help="write the numbers here as well")
    ap.add_argument("--markdown", action="store_true", help="print one Markdown table row a group instead")
    args = ap.parse_args(argv)
    spacings = [float(x) for x in args.spacing.split(",") if x]
    traces = []
    for sweep in args.sweeps:
        for log in sorted(Path(sweep).glob("cells/*/runs/*-trace.mcap")):
            name = log.parent.parent.name
            if args.filter not in name or (args.initial is not None and f"-n{args.initial}-" not in name):
                continue
            tr = read_trace(log)
            if tr is not None:
                traces.append(tr)
    if not traces:
        print("no trace logs found", file=sys.stderr)
        return 2
    out = report(traces, spacings)
    if args.markdown:
        markdown(out)
    else:
        show(out)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
