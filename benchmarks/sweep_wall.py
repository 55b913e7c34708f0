"""Wall time of whole `selfid sweep` processes with the start-grasp memo off and on (and, given
`--before CHECKOUT`, of another checkout's code, e.g. the commit before this work), in the same
run, interleaved (wall time, and the CPU time of the sweep process and its workers); and whether
every configuration's logs give the same tables. First, what the memo saves on one plant build,
for each shipped object.

    .venv/bin/python benchmarks/sweep_wall.py --quick            # subsets: 16 cells of exp1, 18 of exp3
    .venv/bin/python benchmarks/sweep_wall.py                    # exp1's default half (500 cells), exp3 whole (200)
    git worktree add --detach /tmp/before 5bd99f2
    .venv/bin/python benchmarks/sweep_wall.py --quick --before /tmp/before
    .venv/bin/python benchmarks/sweep_wall.py --before /tmp/before --no-memo-off   # this code beside that

Each sweep runs as its own process (`python -m selfid_cli sweep FILE -q`, the experiment's 2
jobs) in a fresh output folder, from the checkout it measures (its folder first on PYTHONPATH);
`SELFID_GRASP_CACHE=0` turns the memo off (plants/sim/grasp.py; the --before code may not read
it). The tables (summary.csv, summary.md, and runs.csv without the log paths and fit times) are made from each
output's logs by this checkout's report code and compared byte for byte. Timings on a shared
machine are noisy: run it on an idle one for figures to quote.
"""

from __future__ import annotations

import argparse
import csv
import io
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

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # this checkout's selfid_cli, whatever an editable install points at

import yaml  # noqa: E402

QUICK = {
    "exp1_initial_actions": {"grid": {"variant": ["default"], "object": ["orange_cube", "pill_bottle"],
                                      "trajectory": ["square", "spiral"], "initial": [10, 20], "repeats": 2}},
    "exp3_transfer": {"grid": {"variant": ["default"], "trajectory": ["square", "spiral"], "repeats": 2},
                      "transfer": {"variant": ["default"], "objects": ["pill_bottle", "apple", "orange_cube"],
                                   "trajectory": ["square", "spiral"], "repeats": 2}},
}
FULL = {"exp1_initial_actions": {"grid": {"variant": ["default"]}}, "exp3_transfer": {}}


def experiment_file(name: str, overrides: dict, out: Path, folder: Path) -> Path:
    """The shipped experiment ``name`` with ``overrides`` (per block), writing into ``out``."""
    doc = yaml.safe_load((ROOT / "configs" / "experiments" / f"{name}.yaml").read_text())
    for block, fields in overrides.items():
        doc[block] = {**doc[block], **fields}
    doc["out"] = str(out)
    path = folder / f"{name}-{out.name}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def cpu() -> float:
    """CPU seconds (user + system) of this process's finished children and theirs."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_sweep(checkout: Path, exp: Path, memo: bool) -> tuple[float, float]:
    """(wall s, CPU s) of one sweep process (its workers included)."""
    env = {**os.environ, "PYTHONPATH": str(checkout), "PYTHONDONTWRITEBYTECODE": "1",
           "SELFID_GRASP_CACHE": "1" if memo else "0"}
    c0, t0 = cpu(), time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "selfid_cli", "sweep", str(exp), "-q"], cwd=checkout, env=env,
                         capture_output=True, text=True)
    dt, dc = time.perf_counter() - t0, cpu() - c0
    if res.returncode != 0:
        raise SystemExit(f"sweep {exp} from {checkout}: exit {res.returncode}\n{res.stdout}\n{res.stderr}")
    return dt, dc


def tables(out: Path) -> dict[str, str]:
    """summary.csv, summary.md and runs.csv (log paths made relative to ``out``) of ``out``'s logs."""
    from selfid_cli.report.inputs import collect
    from selfid_cli.report.tables import write_tables
    rep = out / "tables"
    rep.mkdir()
    write_tables(collect([str(out)]).runs, rep)
    rows = list(csv.DictReader(io.StringIO((rep / "runs.csv").read_text())))
    for r in rows:
        r["log"] = str(Path(r["log"]).resolve().relative_to(out.resolve()))
        r.pop("fit_seconds", None)  # a timing: differs from run to run
    rows.sort(key=lambda r: r["log"])
    return {"summary.csv": (rep / "summary.csv").read_text(), "summary.md": (rep / "summary.md").read_text(),
            "runs.csv": json.dumps(rows)}


def cell_seconds(out: Path) -> tuple[int, float, float]:
    """(cells run, the sweep's own seconds, the mean cell's seconds) from sweep.json."""
    doc = json.loads((out / "sweep.json").read_text())
    ran = [r["seconds"] for r in doc["results"] if not r.get("skipped")]
    return len(ran), doc["seconds"], statistics.mean(ran)


def plant_builds(reps: int) -> None:
    """Building the sim plant of each shipped object in this process, its grasp settled afresh
    (the memo off) and copied from the memo (after one build that fills it): medians, s."""
    from selfid_cli.plants.sim import grasp
    from selfid_cli.plants.sim.config import load_sim_config
    from selfid_cli.plants.sim.objects import load_object
    from selfid_cli.plants.sim.plant import SimPlant
    cfg = load_sim_config()
    print("building the sim plant (median s):  object  memo off  memo on")
    for name in ("pill_bottle", "mustard_bottle", "apple", "orange_cube", "toy_airplane"):
        obj = load_object(name)
        times: dict[str, list[float]] = {"0": [], "1": []}
        SimPlant(cfg, obj, seed=0)  # fills the memo
        for _ in range(reps):
            for memo in times:  # interleaved
                os.environ[grasp.ENV] = memo
                t0 = time.perf_counter()
                SimPlant(cfg, obj, seed=0)
                times[memo].append(time.perf_counter() - t0)
        os.environ.pop(grasp.ENV, None)
        print(f"  {name:16s} {statistics.median(times['0']):8.3f} {statistics.median(times['1']):8.4f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="subsets of the experiments (about a minute)")
    ap.add_argument("--before", type=Path, help="another checkout to time beside this one (the code before)")
    ap.add_argument("--repeats", type=int, default=None, help="sweeps of each configuration (quick: 2, full: 1)")
    ap.add_argument("--keep", action="store_true", help="keep the output folders")
    ap.add_argument("--no-memo-off", action="store_true", help="leave out the memo-off configuration")
    args = ap.parse_args()
    repeats = args.repeats or (2 if args.quick else 1)
    configs = {"memo on": (ROOT, True)} if args.no_memo_off else {"memo off": (ROOT, False), "memo on": (ROOT, True)}
    if args.before is not None:
        configs = {"before": (args.before.resolve(), True), **configs}
    plant_builds(3 if args.quick else 10)
    tmp = Path(tempfile.mkdtemp(prefix="selfid-sweep-wall-"))
    try:
        for name, overrides in (QUICK if args.quick else FULL).items():
            times: dict[str, list[float]] = {c: [] for c in configs}
            cpus: dict[str, list[float]] = {c: [] for c in configs}
            inner: dict[str, list[tuple[int, float, float]]] = {c: [] for c in configs}
            outs: dict[str, Path] = {}
            for r in range(repeats):  # interleaved, the order reversed each repeat: load hits all alike
                for c in (list(configs) if r % 2 == 0 else list(reversed(configs))):
                    checkout, memo = configs[c]
                    out = tmp / f"{name}-{c.replace(' ', '_')}-{r}"
                    exp = experiment_file(name, overrides, out, tmp)
                    wall, used = run_sweep(checkout, exp, memo)
                    times[c].append(wall)
                    cpus[c].append(used)
                    inner[c].append(cell_seconds(out))
                    if c not in outs:
                        outs[c] = out  # the first sweep of each configuration: its tables are compared
                    elif not args.keep:
                        shutil.rmtree(out)
            n = inner["memo on"][0][0]
            print(f"{name}: {n} cells, {repeats} sweep(s) of each configuration, 2 jobs")
            print(f"  {'configuration':14s} {'wall s (median)':>16s} {'runs':>22s} {'CPU s (median)':>15s} "
                  f"{'sweep.json s':>13s} {'mean cell s':>12s}")
            for c in configs:
                runs = " ".join(f"{t:.1f}" for t in times[c])
                print(f"  {c:14s} {statistics.median(times[c]):16.1f} {runs:>22s} {statistics.median(cpus[c]):15.1f} "
                      f"{statistics.median(x[1] for x in inner[c]):13.1f} {statistics.median(x[2] for x in inner[c]):12.3f}")
            for c in [c for c in configs if c != "memo on"]:
                print(f"  {c} / memo on: wall {statistics.median(times[c]) / statistics.median(times['memo on']):.2f}x, "
                      f"CPU {statistics.median(cpus[c]) / statistics.median(cpus['memo on']):.2f}x")
            ref = tables(outs["memo on"])
            for c, out in outs.items():
                if c != "memo on":
                    got = tables(out)
                    differ = [k for k in ref if got.get(k) != ref[k]]
                    print(f"  tables of '{c}' and 'memo on': "
                          + ("identical" if not differ else f"DIFFERENT ({', '.join(differ)})"))
    finally:
        if args.keep:
            print(f"outputs kept in {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
