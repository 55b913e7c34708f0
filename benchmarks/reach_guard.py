"""The reach guard and the grasp-margin stop on every shipped object, with a trajectory that
reaches 9 mm from the start away from the palm (+y) and then runs sideways at that height:

    keypoints [0, 3] [0, 6] [0, 9] [4, 9] [8, 9] [12, 9] [16, 9] [12, 9] [8, 9] [4, 9] [0, 9] (mm)

Per object: `selfid trace` refuses it before moving (exit 2, the session untouched); with
--force, the run with the shipped margin floor (sim.grasp.margin_floor_N) and, for comparison,
without one (0). Each run explores 20 actions on a new session first.

    .venv/bin/python benchmarks/reach_guard.py [--objects a,b] [--jobs 2] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from joblib import Parallel, delayed

OBJECTS = ["pill_bottle", "mustard_bottle", "apple", "orange_cube", "toy_airplane"]
KEYPOINTS = [[0, 3], [0, 6], [0, 9], [4, 9], [8, 9], [12, 9], [16, 9], [12, 9], [8, 9], [4, 9], [0, 9]]


def selfid(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "selfid_cli", *args], capture_output=True, text=True)


def one(name: str, work: Path) -> dict:
    traj = work / "reach9.yaml"
    s = work / name
    out: dict = {"object": name}
    r = selfid("explore", "--session", str(s), "--object", name, "--initial", "20", "-q")
    assert r.returncode == 0, r.stdout + r.stderr
    before = {p: p.read_bytes() for p in s.rglob("*") if p.is_file()}
    r = selfid("trace", str(traj), "--session", str(s), "-q")
    out["refused"] = (r.returncode, r.stderr.strip().splitlines())
    out["untouched"] = before == {p: p.read_bytes() for p in s.rglob("*") if p.is_file()}
    for label, floor in (("floor", None), ("no floor", 0.0)):
        args = ["trace", str(traj), "--session", str(s), "--force", "-q"]
        if floor is not None:
            cfg = work / f"{name}-nofloor.yaml"
            cfg.write_text(f"sim: {{grasp: {{margin_floor_N: {floor}}}}}\n")
            args += ["--config", str(cfg)]
        r = selfid(*args)
        run = json.loads((s / "manifest.json").read_text())["runs"][-1]
        m = run["metrics"]
        out[label] = {"exit": r.returncode, "status": run["status"], "held": m.get("grasp_held"),
                      "reached": f"{m.get('keypoints_reached')}/{m.get('keypoints_total')}", "reason": m.get("reason")}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", default=",".join(OBJECTS))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    work = Path(args.out or tempfile.mkdtemp(prefix="reach_guard-"))
    work.mkdir(parents=True, exist_ok=True)
    (work / "reach9.yaml").write_text("name: reach9\nkeypoints:\n" + "".join(f"  - {k}\n" for k in KEYPOINTS))
    rows = Parallel(n_jobs=args.jobs)(delayed(one)(n, work) for n in args.objects.split(","))
    for r in rows:
        code, lines = r["refused"]
        print(f"{r['object']}: without --force: exit {code}, {len(lines)} line, session untouched {r['untouched']}: "
              f"{lines[-1] if lines else ''}")
        for label in ("floor", "no floor"):
            x = r[label]
            print(f"  --force, {label:8s}: {x['status']:10s} exit {x['exit']}  keypoints {x['reached']:5s}  "
                  f"held at the end {x['held']}  ({x['reason']})")


if __name__ == "__main__":
    main()
