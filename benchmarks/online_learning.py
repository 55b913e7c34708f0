"""What learning while moving costs: GP fits, posterior updates with fixed hyperparameters, and
an MPC step with online learning at its largest dataset, all timed in one run.

1. Fit time (both GP maps, the marginal likelihood optimised with the default 3 restarts), a
   warm-started re-optimisation (no restarts), a posterior recomputed with the hyperparameters
   kept (``condition``: a new Cholesky factor) and one extended by one point (``extend``: O(n^2)),
   at each dataset size; and, at each size, the largest difference between the extended
   posterior's mean and scikit-learn's GPR with the same fitted kernel and no optimizer.
2. One MPC step (Alg. 3, Q = 50, K = 5) plus the online update after it, with the dataset at
   its largest (20 exploratory points + a window of 30 MPC steps): p50 and p99 against the
   33 ms of a 30 Hz camera frame.

    .venv/bin/python benchmarks/online_learning.py [--sizes 20,50,200,1000] [--fit-up-to 200]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from selfid_cli.config.run import VARIANTS
from selfid_cli.core.gpfit import kernel_object
from selfid_cli.core.model import Dataset, GPMap, ManipulationModel
from selfid_cli.core.mpc import mpc_step
from selfid_cli.core.online import LearningParams, OnlineLearner
from selfid_cli.core.trajectory import segment_waypoints
from selfid_cli.runs.threads import one_thread

A = np.array([[0.3, -0.2], [0.25, 0.35]])


def motions(U: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A smooth nonlinear hand: dz = A u + a curvature, mm, with 0.02 mm of noise."""
    dz = U @ A.T + 0.05 * np.sin(U[:, ::-1])
    return np.hstack([dz + rng.normal(0, 0.02, dz.shape), np.zeros((len(U), 1))])


def data(n: int, seed: int = 0) -> Dataset:
    rng = np.random.default_rng(seed)
    U = rng.uniform(-2, 2, (n, 2))
    return Dataset(U, motions(U, rng), ["explore"] * n)


def timed(f, reps: int) -> np.ndarray:
    t = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return np.array(t) * 1e3


def sklearn_gap(g: GPMap, X: np.ndarray, Y: np.ndarray, Xq: np.ndarray) -> float:
    """Largest |mean - sklearn's mean| / max |sklearn's mean| with the fitted kernel, no optimizer."""
    from sklearn.gaussian_process import GaussianProcessRegressor
    Xs = (X - g.x_mean_) / g.x_scale_
    R = g._mean_and_residual(Xs, Y)
    kernel = kernel_object(g.amp_, 1.0 / g.inv_ls_, g.noise_, g.params)
    ref = GaussianProcessRegressor(kernel=kernel, normalize_y=True, optimizer=None).fit(Xs, R)
    Xqs = (Xq - g.x_mean_) / g.x_scale_
    want = ref.predict(Xqs).reshape(len(Xq), -1) + np.hstack([Xqs, np.ones((len(Xq), 1))]) @ g.B_
    got = g.predict(Xq)
    return float(np.max(np.abs(got - want)) / np.max(np.abs(want)))


def same(a: ManipulationModel, b: ManipulationModel) -> bool:
    return all(x.amp_ == y.amp_ and x.noise_ == y.noise_ and np.array_equal(x.inv_ls_, y.inv_ls_)
               and np.array_equal(x.alpha_, y.alpha_) and np.array_equal(x.L_, y.L_)
               for x, y in ((a.forward_, b.forward_), (a.inverse_, b.inverse_)))


def fits(sizes: list[int], fit_up_to: int, sklearn_up_to: int) -> None:
    params = VARIANTS["default"].model
    ref_params = dataclasses.replace(params, fitter="sklearn")
    for p in (params, ref_params):  # imports and first-call costs, untimed
        ManipulationModel(p).fit(data(20), np.random.default_rng(0))
    print("Both GP maps, one BLAS thread. Full fit: the marginal likelihood maximised from the default start and 3\n"
          "random restarts, by scikit-learn (the code before) and by selfid (core/gpfit.py), same data and seed;\n"
          "'same': identical hyperparameters, factor and weights. Extend: one point more, fixed hyperparameters.\n")
    print("dataset  sklearn fit (ms)  selfid fit (ms)  ratio  same  warm re-fit (ms)  condition (ms)"
          "  extend by 1: p50 / p99 (ms)  mean vs sklearn (rel.)")
    for n in sizes:
        d = data(n + 1)
        base = Dataset(d.U[:n], d.dZ[:n], d.phase[:n])
        ref_ms = None
        if n <= sklearn_up_to:
            t0 = time.perf_counter()
            ref = ManipulationModel(ref_params).fit(base, np.random.default_rng(1))
            ref_ms = (time.perf_counter() - t0) * 1e3
        t0 = time.perf_counter()
        m = ManipulationModel(params).fit(base if n <= fit_up_to else data(min(n, fit_up_to)), np.random.default_rng(1))
        full = (time.perf_counter() - t0) * 1e3 if n <= fit_up_to else None
        if n > fit_up_to:  # hyperparameters from a smaller fit, then the posterior on all n points
            m.condition(base)
        identical = "yes" if ref_ms is not None and full is not None and same(m, ref) else "no" if ref_ms is not None and full is not None else "-"
        warm_params = dataclasses.replace(params, restarts=0)
        warm = None
        if n <= fit_up_to:
            t0 = time.perf_counter()
            ManipulationModel(warm_params).fit(base, np.random.default_rng(1), warm=m)
            warm = (time.perf_counter() - t0) * 1e3
        cond = np.median(timed(lambda m=m, base=base: m.condition(base), 5))
        # steady state: point after point (the first extension after a recompute also packs the
        # factor, O(n^2) once: untimed), n + 1 .. n + 20 points
        d = data(n + 21)
        m.condition(Dataset(d.U[:n], d.dZ[:n], d.phase[:n]))
        m.condition(Dataset(d.U[:n + 1], d.dZ[:n + 1], d.phase[:n + 1]), appended=1)
        t_ext = []
        for k in range(n + 2, n + 22):
            more = Dataset(d.U[:k], d.dZ[:k], d.phase[:k])
            t0 = time.perf_counter()
            m.condition(more, appended=1)
            t_ext.append((time.perf_counter() - t0) * 1e3)
        gap = sklearn_gap(m.forward_, d.U, d.dZ[:, :2], np.random.default_rng(2).uniform(-2, 2, (200, 2)))
        fmt = lambda v, w: "-".rjust(w) if v is None else f"{v:{w}.1f}"  # noqa: E731
        ratio = f"{ref_ms / full:5.1f}x" if ref_ms is not None and full is not None else "    -"
        print(f"{n:7d}  {fmt(ref_ms, 16)}  {fmt(full, 15)}  {ratio}  {identical:>4}  {fmt(warm, 16)}"
              f"  {cond:14.2f}  {np.percentile(t_ext, 50):12.3f} / {np.percentile(t_ext, 99):.3f}  {gap:21.1e}")


def online_steps(steps: int) -> None:
    p = VARIANTS["default"]
    rng = np.random.default_rng(3)
    d = data(20)
    m = ManipulationModel(p.model).fit(d, rng)
    learner = OnlineLearner(LearningParams(online=True, window=30), p.model.pom_dims)
    W = segment_waypoints(np.zeros(2), np.array([6.0, 4.0]), 0.25)
    z = np.zeros(3)
    t_mpc, t_learn = [], []
    for i in range(steps):
        t0 = time.perf_counter()
        res = mpc_step(m, z, W, p.mpc, rng)
        t1 = time.perf_counter()
        u = res.control
        dz = motions(u[None, :], rng)[0]
        learner.after_step(d, m, u, dz, rng)
        t2 = time.perf_counter()
        if i >= 30:  # the window is full: the dataset is at its largest
            t_mpc.append((t1 - t0) * 1e3)
            t_learn.append((t2 - t1) * 1e3)
        z = z + dz
        if np.linalg.norm(z[:2] - W[-1]) < 0.5:
            z = np.zeros(3)
    tot = np.array(t_mpc) + np.array(t_learn)
    n_seen = len(learner.active(d))
    print(f"\nMPC step + online update, {n_seen} points seen by the models (20 explore + window 30), "
          f"{len(tot)} steps:")
    for name, t in (("MPC step", t_mpc), ("online update", t_learn), ("both", tot)):
        print(f"  {name:14s} p50 {np.percentile(t, 50):6.2f} ms   p99 {np.percentile(t, 99):6.2f} ms")
    print(f"  a 30 Hz camera frame: 33.3 ms; p99 of both is {np.percentile(tot, 99) / 33.3:.2f} of it")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="20,50,200,1000")
    ap.add_argument("--fit-up-to", type=int, default=1000, help="selfid's full fits above this size: skipped")
    ap.add_argument("--sklearn-up-to", type=int, default=200,
                    help="scikit-learn's full fits above this size (about a minute at 1000): skipped")
    ap.add_argument("--steps", type=int, default=230)
    args = ap.parse_args()
    with one_thread():
        fits([int(s) for s in args.sizes.split(",")], args.fit_up_to, args.sklearn_up_to)
        online_steps(args.steps)


if __name__ == "__main__":
    main()
