"""`selfid trace` against its floor, in one run: a process that only imports numpy and MuJoCo,
builds the trace's model and runs the trace's physics steps.

1. Untimed: a session explored (20 points, orange_cube), then one `selfid trace square` on a copy
   of it with ``mujoco.mj_step`` recorded: the model's MJCF, and before each call the physics
   state (``mjSTATE_INTEGRATION``: positions, velocities, controls, equality switches, ...) and
   the number of steps it ran.
2. Timed, interleaved, ``--repeats`` times: ``python -c pass``; the floor process (import numpy
   and mujoco, compile the MJCF, then for each recorded call set the state and step as many
   steps: the same physics, contact for contact, without the algorithm, session or log); and
   `selfid trace square` on a fresh copy of the session. Prints the medians of wall and CPU
   time (user + system, the process's own: less sensitive than the wall to other load on the
   machine) and the trace's ratio to the floor (goal: at most 1.5x), and the load average.

Bytecode: by default every process reuses compiled modules from a temporary folder
(PYTHONPYCACHEPREFIX, warmed by an untimed round), as an installed or editable package does
after its first command. ``--no-bytecode`` sets PYTHONDONTWRITEBYTECODE=1 as this sandbox does:
selfid's own modules (an editable install's) are then compiled from source in every process,
the libraries' came compiled with their install (the floor imports no selfid module).

``--before PATH[:PATH...]`` adds a second trace, interleaved with the others, whose imports look
in these folders first (PYTHONPATH): a checkout of the code before a change, and the libraries it
ran with (e.g. a folder with another typer unpacked).

    .venv/bin/python benchmarks/trace_floor.py [--repeats 5] [--trajectory square] [--no-bytecode] [--before PATHS]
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

from cli_latency import bytecode_env

RECORD = """
import sys
import mujoco
import numpy as np
import selfid_cli.plants.sim.plant as simplant
out = sys.argv[1]
spec = mujoco.mjtState.mjSTATE_INTEGRATION
states, steps, xml = [], [], []
build = simplant.build_mjcf
def build_and_keep(*a, **k):
    xml.append(build(*a, **k))
    return xml[-1]
simplant.build_mjcf = build_and_keep
step = mujoco.mj_step
def recorded(m, d, nstep=1):
    s = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, s, spec)
    states.append(s)
    steps.append(nstep)
    return step(m, d, nstep=nstep)
mujoco.mj_step = recorded
from selfid_cli.cli.main import main
try:
    main(sys.argv[2:])
except SystemExit as exc:
    assert exc.code == 0, exc.code
assert len(set(xml)) == 1, "one model"
np.savez(out, states=np.array(states), steps=np.array(steps))
open(out + ".xml", "w").write(xml[0])
open(out + ".modules", "w").write(" ".join(sorted(m for m in sys.modules if m.startswith("selfid_cli."))))
print(sum(steps), len(steps))
"""

FLOOR = """
import sys
import numpy as np
import mujoco
rec = np.load(sys.argv[1] + ".npz")
m = mujoco.MjModel.from_xml_string(open(sys.argv[1] + ".xml").read())
d = mujoco.MjData(m)
spec = mujoco.mjtState.mjSTATE_INTEGRATION
for s, n in zip(rec["states"], rec["steps"].tolist()):
    mujoco.mj_setState(m, d, s, spec)
    mujoco.mj_step(m, d, nstep=n)
"""


PHASES = """
import json, os, sys, time
T0 = time.perf_counter()
import numpy, mujoco
T1 = time.perf_counter()
for m in sys.argv[2].split():
    __import__(m)
T2 = time.perf_counter()
import selfid_cli.cli.main as climain, selfid_cli.runs.plan as plan, selfid_cli.runs.lifecycle as lc
import selfid_cli.plants.sim.plant as sp, selfid_cli.core.online as online, selfid_cli.core.controllers as ctl
import selfid_cli.logs.writer as writer
acc, cnt, first = {}, {}, {}
def wrap(owner, name, label):
    f = getattr(owner, name)
    def w(*a, **k):
        first.setdefault(label, time.perf_counter())
        t = time.perf_counter()
        try:
            return f(*a, **k)
        finally:
            acc[label] = acc.get(label, 0.0) + time.perf_counter() - t
            cnt[label] = cnt.get(label, 0) + 1
    setattr(owner, name, w)
for owner, name, label in [(plan, "run", "run"), (plan, "plan", "plan"), (lc, "_starting_point", "load"),
                           (sp.SimPlant, "__init__", "plant"), (sp.SimPlant, "_start_grasp", "grasp"),
                           (lc.CommandRun, "__enter__", "enter"), (lc.CommandRun, "body", "body"),
                           (lc.CommandRun, "__exit__", "exit"), (sp.SimPlant, "execute", "execute"),
                           (ctl.MPCController, "decide", "mpc"), (online.OnlineLearner, "after_step", "online"),
                           (writer.McapLog, "__call__", "log"), (mujoco, "mj_step", "physics"), (os, "fsync", "fsync")]:
    wrap(owner, name, label)
t3 = time.perf_counter()
try:
    climain.main(sys.argv[3:])
except SystemExit as exc:
    assert exc.code == 0, exc.code
t4 = time.perf_counter()
acc.update(imports_numpy_mujoco=T1 - T0, imports_rest=T2 - T1, parse=first["run"] - t3, main=t4 - t3)
acc["fsync_n"] = cnt.get("fsync", 0)
print(json.dumps(acc))
"""


def timed(cmd: list[str], env: dict, cwd: Path) -> tuple[float, float]:
    """(wall s, CPU s: user + system of the process)"""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if res.returncode != 0:
        raise SystemExit(f"{' '.join(cmd[:4])}: exit {res.returncode}\n{res.stderr[-3000:]}")
    return dt, r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--trajectory", default="square")
    ap.add_argument("--no-bytecode", action="store_true", help="compile selfid's modules from source in every process")
    ap.add_argument("--before", default="", help="folders (os.pathsep-separated) put first on PYTHONPATH for a second trace")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="selfid-floor-"))
    env = bytecode_env({**os.environ, "MUJOCO_GL": "disable"}, args.no_bytecode, tmp / "pycache")
    py = sys.executable
    try:
        explored = tmp / "explored"
        subprocess.run([py, "-m", "selfid_cli", "explore", "-s", str(explored), "--object", "orange_cube", "-n", "20",
                        "-q"], env=env, check=True, capture_output=True, cwd=tmp)
        session = tmp / "s"

        def fresh() -> Path:
            shutil.rmtree(session, ignore_errors=True)
            shutil.copytree(explored, session)
            return session

        trace = [py, "-m", "selfid_cli", "trace", args.trajectory, "-s", str(session), "-q"]
        fresh()
        res = subprocess.run([py, "-c", RECORD, str(tmp / "rec"), *trace[3:]], env=env, cwd=tmp, capture_output=True,
                             text=True)
        if res.returncode != 0:
            raise SystemExit(f"recording the trace's physics failed:\n{res.stderr[-3000:]}")
        n_steps, n_calls = (int(v) for v in res.stdout.split()[-2:])
        # every selfid module the trace loaded (typer, yaml, mcap and the rest come with them)
        imports = "import numpy, mujoco, " + ", ".join((tmp / "rec.modules").read_text().split())
        cases = {"python -c pass": [py, "-c", "pass"],
                 "import numpy, mujoco": [py, "-c", "import numpy, mujoco"],
                 "the trace's imports": [py, "-c", imports],
                 "floor (numpy, mujoco, model, physics)": [py, "-c", FLOOR, str(tmp / "rec")],
                 f"selfid trace {args.trajectory}": trace}
        envs = {name: env for name in cases}
        before = "the trace before (--before)"
        if args.before:  # run just before the trace, which stays the last (its manifest is read below)
            last = cases.popitem()
            cases[before] = trace
            cases[last[0]] = last[1]
            envs[before] = {**env, "PYTHONPATH": os.pathsep.join(
                [str(Path(p).resolve()) for p in args.before.split(os.pathsep)] + [env.get("PYTHONPATH", "")]).rstrip(os.pathsep)}
        times: dict[str, list[float]] = {k: [] for k in cases}
        cpus: dict[str, list[float]] = {k: [] for k in cases}
        load0 = os.getloadavg()
        for r in range(args.repeats + 1):  # the first round untimed (bytecode, caches)
            for name, cmd in cases.items():
                if cmd is trace:
                    fresh()
                dt, cpu = timed(cmd, envs[name], tmp)
                if r:
                    times[name].append(dt)
                    cpus[name].append(cpu)
        load1 = os.getloadavg()
        med = {k: statistics.median(v) for k, v in times.items()}
        cmed = {k: statistics.median(v) for k, v in cpus.items()}
        print(f"bytecode: {'selfid compiled from source in every process' if args.no_bytecode else 'cached'}; "
              f"load average (1 min) {load0[0]:.2f} at the start, {load1[0]:.2f} at the end, on {os.cpu_count()} cores")
        print(f"the trace's physics: {n_steps} steps in {n_calls} calls of mj_step; medians of {args.repeats}, interleaved")
        print(f"{'process':40s} {'wall s':>8s} {'min s':>7s} {'CPU s':>7s}")
        for name, t in times.items():
            print(f"{name:40s} {med[name]:8.3f} {min(t):7.3f} {cmed[name]:7.3f}")
        fl = "floor (numpy, mujoco, model, physics)"
        floor = med[fl]
        tr = med[f"selfid trace {args.trajectory}"]
        print(f"trace / floor: {tr / floor:.2f}x wall (goal: at most 1.5x), {cmed[f'selfid trace {args.trajectory}'] / cmed[fl]:.2f}x "
              f"CPU; the trace's wall above the floor: {tr - floor:.3f} s")
        if args.before:
            print(f"before / floor: {med[before] / floor:.2f}x wall, {cmed[before] / cmed[fl]:.2f}x CPU; before / now: "
                  f"{med[before] / tr:.2f}x wall, {cmed[before] / cmed[f'selfid trace {args.trajectory}']:.2f}x CPU")
        print(f"the trace's parts, in-process wall time (medians of {args.repeats} runs; the physics and the "
              "start grasp's physics are in the floor too):")
        parts = []
        for _ in range(args.repeats):
            fresh()
            res = subprocess.run([py, "-c", PHASES, "", (tmp / "rec.modules").read_text(), *trace[3:]], env=env, cwd=tmp,
                                 capture_output=True, text=True)
            if res.returncode != 0:
                raise SystemExit(f"the parts' probe failed:\n{res.stderr[-3000:]}")
            parts.append(json.loads(res.stdout.splitlines()[-1]))
        ph = {k: statistics.median(p.get(k, 0.0) for p in parts) for k in parts[0]}
        rows = [
            ("imports: numpy and mujoco (the floor's too)", ph["imports_numpy_mujoco"]),
            ("imports: the rest (selfid, typer, yaml, mcap, ...)", ph["imports_rest"]),
            ("command parsing (typer) up to the run", ph["parse"]),
            ("plan: configuration, session, trajectory, provenance", ph["plan"]),
            ("the session's dataset and model read", ph["load"]),
            ("plant built (MJCF, compile: the floor's too), not its grasp", ph["plant"] - ph["grasp"]),
            ("start grasp (its physics are the floor's)", ph["grasp"]),
            ("run started: manifest, journal, log opened", ph["enter"]),
            ("plant steps (their physics are the floor's)", ph["execute"]),
            ("MPC (controller.decide)", ph["mpc"]),
            ("online updates (after_step)", ph["online"]),
            ("log records (JSON, MCAP chunks flushed)", ph["log"]),
            ("the loop's own bookkeeping (body minus the above)",
             ph["body"] - ph["execute"] - ph["mpc"] - ph["online"] - ph["log"]),
            ("run ended: dataset, model, log closed, manifest, summary", ph["exit"]),
            (f"  fsyncs, in the parts above ({int(ph['fsync_n'])})", ph["fsync"]),
            ("all of mj_step (the floor's physics)", ph["physics"]),
            ("main() in all", ph["main"]),
        ]
        for name, v in rows:
            print(f"  {name:62s} {v * 1e3:8.1f} ms")
        metrics = json.loads((session / "manifest.json").read_text())["runs"][-1]["metrics"]
        extra = med["the trace's imports"] - med["import numpy, mujoco"]
        print(f"where it goes (the last trace's own timers, and the imports' medians): its imports beyond numpy and mujoco "
              f"{extra:.3f} s; MPC {metrics['time_mpc_s']:.3f} s, fits and online updates {metrics['time_fit_s']:.3f} s, "
              f"plant {metrics['time_plant_s']:.3f} s (physics and the rest of the plant's step); the rest (building the plant and settling "
              f"its grasp, command parsing, session files, log) {tr - med['import numpy, mujoco'] - extra - metrics['time_mpc_s'] - metrics['time_fit_s'] - metrics['time_plant_s']:.3f} s")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
