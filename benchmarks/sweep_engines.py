"""One sweep (40 cells by default) run by each engine in one run: loky (joblib, the default), Ray and Dask
(selfid_cli/experiments/engines.py, each starting a local cluster of ``--jobs`` CPUs), each a
whole `selfid sweep` process; wall and CPU (the process and every descendant it waited for), and
whether every cell's status and metrics (all but timings) equal loky's.

    .venv/bin/python benchmarks/sweep_engines.py [--engines loky,ray,dask] [--jobs 2] [--repeats 1] [--objects 5] [--seeds 2]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

OBJECTS = ["pill_bottle", "mustard_bottle", "apple", "orange_cube", "toy_airplane"]
GRID = """name: engines
out: {out}
n_jobs: {jobs}
backend: {backend}
grid:
  variant: [default]
  object: [{objects}]
  trajectory: [triangle, square, pi, spiral]
  initial: [20]
  sigma: [0.1]
  repeats: {seeds}
"""


def results(out: Path) -> dict:
    res = json.loads((out / "sweep.json").read_text())["results"]
    return {r["cell"]["name"]: (r["status"], {k: v for k, v in r.get("metrics", {}).items()
                                              if "time" not in k and "second" not in k}) for r in res}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engines", default="loky,ray,dask")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--objects", type=int, default=5, help="the first N of the five objects")
    ap.add_argument("--seeds", type=int, default=2, help="seeds a cell (5 objects x 4 trajectories x 2: 40 cells)")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="selfid-engines-"))
    env = {**os.environ, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}  # a local Ray on loopback
    try:
        rows = []
        ref = None
        for r in range(args.repeats):
            for backend in args.engines.split(","):
                out = tmp / f"out_{backend}_{r}"
                f = tmp / f"{backend}.yaml"
                f.write_text(GRID.format(out=out, jobs=args.jobs, backend=backend, seeds=args.seeds,
                                         objects=", ".join(OBJECTS[: args.objects])))
                before = resource.getrusage(resource.RUSAGE_CHILDREN)
                t0 = time.perf_counter()
                res = subprocess.run([sys.executable, "-m", "selfid_cli", "sweep", str(f), "-q"], env=env,
                                     capture_output=True, text=True, cwd=tmp)
                wall = time.perf_counter() - t0
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                if res.returncode != 0:
                    raise SystemExit(f"{backend}: exit {res.returncode}\n{res.stderr[-3000:]}")
                cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
                got = results(out)
                ref = got if ref is None else ref
                rows.append((backend, wall, cpu, len(got), sum(s == "finished" for s, _ in got.values()), got == ref))
                shutil.rmtree(out)
        print(f"{args.objects * 4 * args.seeds} cells (default variant, {args.objects} objects x 4 trajectories x "
              f"{args.seeds} seeds), {args.jobs} jobs, in run order:")
        print(f"{'engine':8s} {'wall s':>8s} {'CPU s':>8s} {'cells':>6s} {'finished':>9s}  results equal loky's")
        for backend, wall, cpu, n, fin, same in rows:
            print(f"{backend:8s} {wall:8.1f} {cpu:8.1f} {n:6d} {fin:9d}  {'yes' if same else 'NO'}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
