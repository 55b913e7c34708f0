"""Kill `selfid explore` with SIGKILL at random moments, then check that nothing it did was lost.

One session; each round starts `selfid explore --initial N` on it and kills it: at a random
number of actions done (0..N, watched through the session's journal), after a further random
0-50 ms (mid-step: between actions, inside the physics, inside the log write), or at a random
moment of the fit and the save that follow the N actions. After the last round one more explore
runs to its end. Then, for every killed run:

* lost: actions its log shows made (a control with the observation after it) that are not in
  the session's final dataset -- must be 0;
* twice: points of the final dataset counted more than once -- must be 0;

and the final dataset must be exactly the journal, point for point, bit for bit.

    .venv/bin/python benchmarks/kill_explore.py [--kills 20] [--initial 20] [--seed 0] [--out DIR]
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

from selfid_cli.logs.writer import read_log
from selfid_cli.store.journal import JOURNAL, read_points
from selfid_cli.store.session import Session


def _lines(path: Path) -> int:
    try:
        return path.read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def _logged_actions(log: Path) -> list[tuple]:
    """(u applied, dz) of each exploratory action the log shows complete."""
    data = read_log(log)
    obs = {o["t"]: np.array(o["z_mm"]) for o in data.get("observation", [])}
    return [(tuple(c["applied"]), tuple(obs[c["t"] + 1] - obs[c["t"]])) for c in data.get("control", [])
            if c["phase"] == "explore" and c["t"] + 1 in obs and c["t"] in obs]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kills", type=int, default=20)
    ap.add_argument("--initial", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    rnd = random.Random(args.seed)
    work = Path(args.out or tempfile.mkdtemp(prefix="kill_explore-"))
    s = work / "session"
    journal = s / JOURNAL
    where = []
    for k in range(args.kills):
        before = _lines(journal)
        target = rnd.randint(0, args.initial)
        proc = subprocess.Popen([sys.executable, "-m", "selfid_cli", "explore", "--session", str(s), "--initial",
                                 str(args.initial), "--seed", str(k), "-q"], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        while _lines(journal) - before < target and proc.poll() is None:
            time.sleep(0.001)
        time.sleep(rnd.uniform(0, 0.05) if target < args.initial else rnd.uniform(0, 8.0))
        alive = proc.poll() is None
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        where.append((target, _lines(journal) - before, alive))
    final = subprocess.run([sys.executable, "-m", "selfid_cli", "explore", "--session", str(s), "--initial", "4",
                            "--seed", "99", "-q"], capture_output=True, text=True)
    assert final.returncode == 0, final.stdout + final.stderr
    sess = Session.open(s)
    data = sess.load_dataset()
    points = read_points(journal, 2)
    rows = [(tuple(u), tuple(dz)) for u, dz in zip(data.U.tolist(), data.dZ.tolist())]
    same = len(points) == len(rows) and all((tuple(p.u), tuple(p.dz)) == r for p, r in zip(points, rows))
    twice = sum(n - 1 for n in Counter(rows).values() if n > 1)
    runs = sess.manifest["runs"]
    lost = in_log = ahead = 0
    for run in runs[:-1]:
        logged = _logged_actions(s / run["log"]) if (s / run["log"]).exists() else []
        mine = [(tuple(p.u), tuple(p.dz)) for p in points if p.run == run["id"]]
        in_log += len(logged)
        for u, dz in logged:
            if not any(np.allclose(u, a, rtol=0, atol=1e-12) and np.allclose(dz, b, rtol=0, atol=1e-9) for a, b in mine):
                lost += 1
        ahead += max(0, len(mine) - len(logged))
    statuses = Counter(r["status"] for r in runs[:-1])
    print(f"{args.kills} SIGKILLs of `selfid explore --initial {args.initial}` on one session ({work})")
    print(f"  killed after 0..{args.initial} actions, as planned and as done: "
          + ", ".join(f"{t}->{d}" for t, d, _ in where))
    print(f"  processes still running when killed: {sum(a for _, _, a in where)}/{args.kills}; "
          f"runs recorded: {dict(statuses)}")
    print(f"  exploratory actions the killed runs' logs show: {in_log}; lost: {lost}; counted twice: {twice}")
    print(f"  in the journal but not yet in the log (the action in flight): {ahead}")
    print(f"  final dataset {len(rows)} points = the journal's {len(points)} lines, bit for bit: {same}; "
          f"model fitted on {sess.load_model().n_points_}")
    ok = lost == 0 and twice == 0 and same
    print("OK" if ok else "FAILED")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    os.environ.setdefault("MPLBACKEND", "Agg")
    main()
