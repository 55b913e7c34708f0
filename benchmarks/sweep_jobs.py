"""Why `--jobs 2` does or does not speed a sweep up, in one run: the same sweep (40 cells by
default) at --jobs 1 and --jobs 2, interleaved, each a whole `selfid sweep` process (loky), and
for each: wall, CPU (the sweep and the workers it waited for), the cells' own seconds (each
cell's time in its worker, sweep.json), what the sweep spent beyond its cells (wall minus the
cells' seconds over the jobs: the workers' start-up, imports and the first start grasps), and how
busy the machine's cores were meanwhile (/proc/stat), by this sweep and by everything else --
a second job can only use a core that the other processes leave idle.

    .venv/bin/python benchmarks/sweep_jobs.py [--repeats 2] [--objects 5] [--seeds 2]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from sweep_engines import GRID, OBJECTS, results


def busy_jiffies() -> tuple[int, int]:
    """(busy, total) jiffies of all cores since boot (/proc/stat's cpu line)."""
    f = [int(x) for x in Path("/proc/stat").read_text().splitlines()[0].split()[1:]]
    idle = f[3] + f[4]  # idle, iowait
    return sum(f[:8]) - idle, sum(f[:8])


def report(rows: dict[int, list[dict]], args: argparse.Namespace, ncpu: int) -> None:
    """The table, one line a sweep, and the medians' ratios."""
    n = rows[1][0]["n"]
    print(f"{n} cells (default variant, {args.objects} objects x 4 trajectories x {args.seeds} seeds), loky, "
          f"{args.repeats} sweeps a setting, alternated; {ncpu} cores")
    print(f"{'jobs':>4s} {'wall s':>7s} {'CPU s':>7s} {'cell s p50':>10s} {'cells sum s':>11s} "
          f"{'beyond cells s':>14s} {'cores busy':>10s} {'ours':>5s} {'others':>6s} {'load':>5s}  results equal")
    for jobs, rs in rows.items():
        for x in rs:
            print(f"{jobs:4d} {x['wall']:7.1f} {x['cpu']:7.1f} {x['cell']:10.3f} {x['sum']:11.1f} {x['beyond']:14.1f} "
                  f"{x['busy']:10.2f} {x['ours']:5.2f} {x['busy'] - x['ours']:6.2f} {x['load']:5.1f}  "
                  f"{'yes' if x['same'] else 'NO'}")
    med = {j: {k: statistics.median(x[k] for x in rs) for k in ("wall", "cpu", "cell", "beyond", "busy", "ours")}
           for j, rs in rows.items()}
    idle1 = ncpu - med[1]["busy"]
    print(f"medians: jobs 1 / jobs 2 wall {med[1]['wall'] / med[2]['wall']:.2f}x; CPU jobs 2 / jobs 1 "
          f"{med[2]['cpu'] / med[1]['cpu']:.2f}x; a cell's seconds at jobs 2 / jobs 1 {med[2]['cell'] / med[1]['cell']:.2f}x; "
          f"beyond the cells {med[1]['beyond']:.1f} s (jobs 1) and {med[2]['beyond']:.1f} s (jobs 2); "
          f"cores left idle while jobs 1 ran: {idle1:.2f} of {ncpu} (what a second job could use)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--objects", type=int, default=5, help="the first N of the five objects")
    ap.add_argument("--seeds", type=int, default=2, help="seeds a cell (5 objects x 4 trajectories x 2: 40 cells)")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="selfid-jobs-"))
    ncpu = os.cpu_count() or 1
    rows: dict[int, list[dict]] = {1: [], 2: []}
    ref = None
    try:
        for r in range(args.repeats):
            for jobs in (1, 2) if r % 2 == 0 else (2, 1):  # alternated: a trend in the load hits both
                out = tmp / f"out_{jobs}_{r}"
                f = tmp / f"jobs{jobs}.yaml"
                f.write_text(GRID.format(out=out, jobs=jobs, backend="loky", seeds=args.seeds,
                                         objects=", ".join(OBJECTS[: args.objects])))
                r0, (b0, t0j) = resource.getrusage(resource.RUSAGE_CHILDREN), busy_jiffies()
                load0 = os.getloadavg()[0]
                t0 = time.perf_counter()
                res = subprocess.run([sys.executable, "-m", "selfid_cli", "sweep", str(f), "-q"],
                                     capture_output=True, text=True, cwd=tmp)
                wall = time.perf_counter() - t0
                r1, (b1, t1j) = resource.getrusage(resource.RUSAGE_CHILDREN), busy_jiffies()
                if res.returncode != 0:
                    raise SystemExit(f"--jobs {jobs}: exit {res.returncode}\n{res.stderr[-3000:]}")
                cpu = r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime
                cells = [c["seconds"] for c in json.loads((out / "sweep.json").read_text())["results"]]
                got = results(out)
                ref = got if ref is None else ref
                busy = (b1 - b0) / max(1, t1j - t0j) * ncpu  # cores busy on average, everything
                rows[jobs].append({"wall": wall, "cpu": cpu, "cell": statistics.median(cells), "sum": sum(cells),
                                   "beyond": wall - sum(cells) / jobs, "busy": busy, "ours": cpu / wall,
                                   "load": (load0 + os.getloadavg()[0]) / 2, "same": got == ref, "n": len(cells)})
                shutil.rmtree(out)
        report(rows, args, ncpu)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
