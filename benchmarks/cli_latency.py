"""Wall time of whole `selfid` processes, beside `python -c pass` measured in the same run:
`selfid --help`, a bad-input error (an unknown trajectory), and `selfid trace square` on a
freshly explored session (a copy of one explored beforehand, untimed, so every repeat traces
the same 20-point dataset), each repeated; medians, and the ratio to the interpreter's own
start-up. Also whether the trace imported scikit-learn (it should not: a saved model carries
what the fast path needs).

Bytecode: the processes write and reuse their compiled modules in a temporary folder
(PYTHONPYCACHEPREFIX; warmed by an untimed run), as an installed or editable package does after
its first command. ``--no-bytecode`` compiles every module from source each time instead
(PYTHONDONTWRITEBYTECODE=1, as some sandboxes set it).

    .venv/bin/python benchmarks/cli_latency.py [--repeats 5] [--no-bytecode]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SELFID = [sys.executable, "-m", "selfid_cli"]


def wall(cmd: list[str], env: dict, expect: int) -> float:
    t0 = time.perf_counter()
    res = subprocess.run(cmd, env=env, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if res.returncode != expect:
        raise SystemExit(f"{' '.join(cmd)}: exit {res.returncode}, expected {expect}\n{res.stderr}")
    return dt


def bytecode_env(env: dict, no_bytecode: bool, cache: Path) -> dict:
    """``env`` with compiled modules written to and reused from ``cache`` (as an installed package's
    after its first command), or, ``no_bytecode``, with none written (PYTHONDONTWRITEBYTECODE=1)."""
    if no_bytecode:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        env.pop("PYTHONPYCACHEPREFIX", None)
    else:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(cache)
    return env


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-bytecode", action="store_true", help="compile every module from source in every process")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="selfid-latency-"))
    env = bytecode_env(dict(os.environ), args.no_bytecode, tmp / "pycache")
    try:
        explored = tmp / "explored"
        subprocess.run([*SELFID, "explore", "-s", str(explored), "--object", "orange_cube", "-n", "20", "-q"],
                       env=env, check=True, capture_output=True)
        session = tmp / "s"

        def fresh() -> None:  # untimed: the trace always starts from the explored session
            shutil.rmtree(session, ignore_errors=True)
            shutil.copytree(explored, session)

        cases = {
            "python -c pass": ([sys.executable, "-c", "pass"], 0),
            "selfid --help": ([*SELFID, "--help"], 0),
            "bad input (exit 2)": ([*SELFID, "trace", "no_such_path", "-s", str(explored), "-q"], 2),
            "selfid trace square": ([*SELFID, "trace", "square", "-s", str(session), "-q"], 0),
        }
        fresh()
        wall(cases["selfid trace square"][0], env, 0)  # untimed warm-up (bytecode, caches)
        times: dict[str, list[float]] = {k: [] for k in cases}
        for _ in range(args.repeats):  # interleaved, so load changes hit every case alike
            for name, (cmd, code) in cases.items():
                if name == "selfid trace square":
                    fresh()
                times[name].append(wall(cmd, env, code))
        base = statistics.median(times["python -c pass"])
        print(f"bytecode: {'compiled from source in every process' if args.no_bytecode else 'cached'}")
        print(f"{'process':24s} {'median s':>9s} {'min s':>7s} {'x python':>9s}")
        for name, t in times.items():
            print(f"{name:24s} {statistics.median(t):9.3f} {min(t):7.3f} {statistics.median(t) / base:9.1f}")
        fresh()
        probe = subprocess.run([sys.executable, "-c",
                                "import sys; from selfid_cli.cli.main import main\n"
                                "try:\n    main(['trace', 'square', '-s', sys.argv[1], '-q'])\n"
                                "except SystemExit:\n    pass\n"
                                "print('sklearn' in sys.modules)", str(session)],
                               env=env, capture_output=True, text=True)
        print(f"trace imported scikit-learn: {probe.stdout.strip().splitlines()[-1]}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
