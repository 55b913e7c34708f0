"""SIGTERM and SIGHUP during `selfid explore` and `selfid trace` on the simulated hand.

Each case starts the command, waits until it is busy (explore: a random number of actions made,
watched through the session's journal; trace: a random number of MPC steps in its log), sends the
signal and checks what the issue asks: exit 128 + n (143, 129), the run recorded 'interrupted',
its log finished (the seeking MCAP reader opens it), the dataset saved in dataset.npz with
every action the log shows.

    .venv/bin/python benchmarks/signals_sim.py [--repeats 2] [--seed 0] [--out DIR]
"""

from __future__ import annotations

import argparse
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader

from selfid_cli.logs.reader import LogError
from selfid_cli.logs.writer import read_log
from selfid_cli.store.journal import JOURNAL
from selfid_cli.store.session import Session


def _lines(path: Path) -> int:
    try:
        return path.read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def _controls(log: Path) -> int:
    """Controls in a log being written (none while it is not a log yet)."""
    try:
        return len(read_log(log).get("control", []))
    except (OSError, LogError):
        return 0


def selfid(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "selfid_cli", *args, "-q"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def one(work: Path, command: str, sig: int, rnd: random.Random, k: int) -> tuple[str, bool]:
    s = work / f"{command}-{signal.Signals(sig).name}-{k}"
    if command == "trace":
        p = selfid("explore", "--session", str(s), "--initial", "20")
        assert p.wait() == 0, p.communicate()
        proc = selfid("trace", "spiral", "--session", str(s))
        log = s / "runs" / "002-trace.mcap"
        target = rnd.randint(3, 30)  # MPC steps in the log (the spiral takes about 50): the trace is busy
        while _controls(log) < target and proc.poll() is None:
            time.sleep(0.005)
    else:
        proc = selfid("explore", "--session", str(s), "--initial", "40")
        target = rnd.randint(3, 35)
        while _lines(s / JOURNAL) < target and proc.poll() is None:
            time.sleep(0.002)
        time.sleep(rnd.uniform(0, 0.03))
    busy = proc.poll() is None
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=300)
    sess = Session.open(s)
    run = sess.manifest["runs"][-1]
    log = s / run["log"]
    with open(log, "rb") as f:
        finished_log = make_reader(f).get_summary() is not None
    data = read_log(log)
    observed = {o["t"] for o in data.get("observation", [])}
    # the actions that join the dataset: exploratory and adapting ones, and (online learning, the
    # default's) MPC steps -- each with the observation after it
    logged = sum(1 for c in data.get("control", [])
                 if c["phase"] in ("explore", "adapt", "mpc") and c["t"] + 1 in observed)
    before = 20 if command == "trace" else 0
    saved = len(sess.load_dataset() or []) if sess.manifest["artifacts"].get("dataset.npz") else 0
    ok = (busy and proc.returncode == 128 + sig and run["status"] == "interrupted" and finished_log
          and not sess.unsaved_points() and saved == before + logged)
    return (f"{command:7s} {signal.Signals(sig).name:7s} exit {proc.returncode}  status {run['status']:11s} "
            f"log finished {finished_log}  actions in the log {logged:2d}, dataset saved {saved:2d} points "
            f"(+{before} before)  {'ok' if ok else 'FAILED'}  ({run['metrics'].get('reason')})"), ok


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    rnd = random.Random(args.seed)
    work = Path(args.out or tempfile.mkdtemp(prefix="signals_sim-"))
    work.mkdir(parents=True, exist_ok=True)
    results = [one(work, c, sig, rnd, k) for k in range(args.repeats) for c in ("explore", "trace")
               for sig in (signal.SIGTERM, signal.SIGHUP)]
    print("\n".join(line for line, _ in results))
    sys.exit(0 if all(ok for _, ok in results) else 1)


if __name__ == "__main__":
    main()
