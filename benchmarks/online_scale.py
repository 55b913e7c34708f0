"""Online learning's cost against the dataset's size, and a 10x longer trace against the short one,
all in one run.

1. Per step (``OnlineLearner.after_step``: the executed step joins the dataset, the window
   slides, both GP maps are re-conditioned), window 50, on datasets of 20 exploratory points and
   100 .. 100,000 points in all (the rest MPC steps, as a long session on a real hand makes):
   p50 and p99 over ``--steps`` steps, one BLAS thread, and the largest p50 over the smallest.
2. Whole processes (`selfid trace`, the sim, a fresh copy of one explored session each time):
   the square's eight keypoints once and ten times over, and a one-keypoint trajectory reached
   without a step (the start-up: interpreter, imports, plant, session). Prints the long trace's
   wall minus the start-up over ten times the short one's minus the start-up; medians of
   ``--repeats``, interleaved.

    .venv/bin/python benchmarks/online_scale.py [--sizes 100,1000,10000,100000] [--steps 300] [--repeats 3]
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

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # this checkout's selfid_cli

from selfid_cli.config.run import VARIANTS  # noqa: E402
from selfid_cli.core.model import Dataset, GPMap, ManipulationModel  # noqa: E402
from selfid_cli.core.online import LearningParams, OnlineLearner  # noqa: E402
from selfid_cli.core.records import Phase  # noqa: E402
from selfid_cli.runs.threads import one_thread  # noqa: E402

A = np.array([[0.3, -0.2], [0.25, 0.35]])
SQUARE = [[0.0, -3.0], [3.0, -3.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0], [-3.0, 3.0], [-3.0, 0.0], [-3.0, -3.0]]


def motions(U: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A smooth nonlinear hand as in benchmarks/online_learning.py, 0.02 mm of noise."""
    dz = U @ A.T + 0.05 * np.sin(U[:, ::-1])
    return np.hstack([dz + rng.normal(0, 0.02, dz.shape), np.zeros((len(U), 1))])


def per_step(size: int, steps: int, window: int) -> np.ndarray:
    """after_step's time, ms, for ``steps`` steps on a dataset of ``size`` points."""
    rng = np.random.default_rng(size)
    U = rng.uniform(-2, 2, (size, 2))
    data = Dataset(U, motions(U, rng), [Phase.EXPLORE] * 20 + [Phase.MPC] * (size - 20))
    params = VARIANTS["default"].model
    learner = OnlineLearner(LearningParams(online=True, window=window), params.pom_dims)
    model = ManipulationModel(params).fit(Dataset(U[:20], data.dZ[:20], data.phase[:20]), rng)
    model.condition(learner.training_data(data))  # untimed: the session's first look at its rows
    t = []
    for _ in range(steps):
        u = rng.uniform(-2, 2, 2)
        dz = motions(u[None, :], rng)[0]
        t0 = time.perf_counter()
        learner.after_step(data, model, u, dz, rng)
        t.append(time.perf_counter() - t0)
    assert len(learner.active(data)) == 20 + window
    return np.array(t) * 1e3


def scaling(sizes: list[int], steps: int, window: int) -> None:
    print(f"Per online step (after_step), window {window}, 20 exploratory points, one BLAS thread, {steps} steps:")
    print(f"{'dataset':>8s} {'p50 ms':>8s} {'p99 ms':>8s}")
    p50 = []
    for n in sizes:
        t = per_step(n, steps, window)
        p50.append(float(np.median(t)))
        print(f"{n:8d} {p50[-1]:8.3f} {np.percentile(t, 99):8.3f}")
    print(f"largest p50 / smallest: {max(p50) / min(p50):.2f}x (goal: at most 1.3x, and each at most 1 ms)")


def crossover(sizes: list[int]) -> None:
    """The two maps' posterior with fixed hyperparameters after one step, at n points: recomputed
    (``condition``) against updated in place -- a point dropped and one appended (``slide``,
    core/sliding.py) and a point appended only (``extend``, core/bordered.py); medians of 35 steps."""
    import copy

    params = VARIANTS["default"].model
    rng = np.random.default_rng(7)
    U = rng.uniform(-2, 2, (max(sizes) + 60, 2))
    dZ = motions(U, rng)

    def rows(a: int, b: int) -> Dataset:
        return Dataset(U[a:b], dZ[a:b], [Phase.EXPLORE] * (b - a))

    base = ManipulationModel(params).fit(rows(0, 20), rng)
    saved = GPMap.SLIDE_MIN, GPMap.EXTEND_MIN
    print("\nOne step's posterior update, both maps, fixed hyperparameters (ms, medians of 35 steps):")
    print(f"{'points':>7s} {'recompute':>10s} {'slide':>8s} {'ratio':>6s} {'recompute':>10s} {'extend':>8s} {'ratio':>6s}")
    try:
        for n in sizes:
            t = {}
            for mode in ("recompute_slide", "slide", "recompute_extend", "extend"):
                m = copy.deepcopy(base)
                GPMap.SLIDE_MIN = 10**9 if mode == "recompute_slide" else 0
                GPMap.EXTEND_MIN = 10**9 if mode == "recompute_extend" else 0
                m.condition(rows(0, n))
                dt = []
                for k in range(1, 41):
                    t0 = time.perf_counter()
                    if "slide" in mode:
                        m.condition(rows(k, n + k), appended=1, removed=[0])
                    else:
                        m.condition(rows(0, n + k), appended=1)
                    dt.append(time.perf_counter() - t0)
                t[mode] = float(np.median(dt[5:])) * 1e3
            print(f"{n:7d} {t['recompute_slide']:10.3f} {t['slide']:8.3f} {t['slide'] / t['recompute_slide']:6.2f}"
                  f" {t['recompute_extend']:10.3f} {t['extend']:8.3f} {t['extend'] / t['recompute_extend']:6.2f}")
    finally:
        GPMap.SLIDE_MIN, GPMap.EXTEND_MIN = saved
    print(f"in use: slide above {saved[0]} points, extend above {saved[1]} (below: recompute)")


def trajectory(path: Path, keypoints: list[list[float]]) -> Path:
    lines = [f"name: {path.stem}", "units: mm", "frame: relative", "keypoints:"]
    lines += [f"  - [{x:.3f}, {y:.3f}]" for x, y in keypoints]
    path.write_text("\n".join(lines) + "\n")
    return path


def traces(repeats: int) -> None:
    tmp = Path(tempfile.mkdtemp(prefix="selfid-scale-"))
    env = {**os.environ, "PYTHONPYCACHEPREFIX": str(tmp / "pycache")}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    selfid = [sys.executable, "-m", "selfid_cli"]
    try:
        explored = tmp / "explored"
        subprocess.run([*selfid, "explore", "-s", str(explored), "--object", "orange_cube", "-n", "20", "-q"],
                       env=env, check=True, capture_output=True, cwd=tmp)
        cases = {"start-up (0 steps)": trajectory(tmp / "zero.yaml", [[0.0, -0.3]]),
                 "square once": trajectory(tmp / "once.yaml", SQUARE),
                 "square 10 times": trajectory(tmp / "ten.yaml", SQUARE * 10)}
        walls: dict[str, list[float]] = {k: [] for k in cases}
        mpc: dict[str, int] = {}
        for r in range(repeats + 1):  # the first round untimed (bytecode, caches)
            for name, traj in cases.items():
                session = tmp / "s"
                shutil.rmtree(session, ignore_errors=True)
                shutil.copytree(explored, session)
                t0 = time.perf_counter()
                res = subprocess.run([*selfid, "trace", str(traj), "-s", str(session), "-q"], env=env,
                                     capture_output=True, text=True, cwd=tmp)
                dt = time.perf_counter() - t0
                if res.returncode != 0:
                    raise SystemExit(f"trace {traj.name}: exit {res.returncode}\n{res.stderr}")
                if r:
                    walls[name].append(dt)
                mpc[name] = _mpc_steps(session)
        med = {k: statistics.median(v) for k, v in walls.items()}
        print(f"\nWhole `selfid trace` processes (sim, orange_cube, a fresh copy of a 20-point session), medians of {repeats}:")
        for name in cases:
            print(f"  {name:20s} {med[name]:7.3f} s  ({mpc[name]} MPC steps; each: {', '.join(f'{w:.3f}' for w in walls[name])})")
        s = med["start-up (0 steps)"]
        short, long_ = med["square once"] - s, med["square 10 times"] - s
        print(f"  (10x - start-up) / (10 x (1x - start-up)) = {long_ / (10 * short):.2f} (goal: at most 1.2); "
              f"per MPC step {long_ / mpc['square 10 times'] * 1e3:.2f} ms against {short / mpc['square once'] * 1e3:.2f} ms")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _mpc_steps(session: Path) -> int:
    import json
    return int(json.loads((session / "manifest.json").read_text())["runs"][-1]["metrics"]["mpc_steps"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="100,1000,10000,100000")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--window", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-traces", action="store_true", help="only the per-step parts")
    ap.add_argument("--crossover", default="40,64,80,100,150,200,400", help="sizes for the update's crossover; '' to skip")
    args = ap.parse_args()
    with one_thread():
        scaling([int(s) for s in args.sizes.split(",")], args.steps, args.window)
        if args.crossover and hasattr(GPMap, "SLIDE_MIN"):  # the code before this work has no slide
            crossover([int(s) for s in args.crossover.split(",")])
    if not args.no_traces:
        traces(args.repeats)


if __name__ == "__main__":
    main()
