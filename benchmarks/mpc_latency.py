"""Latency of one MPC step (Alg. 3), Q = 50 rollouts, K = 5 steps, models fitted on 30 points.

Three ways of evaluating the fitted GPs, timed many times in the same run:
  (a) scikit-learn predict, one call per rollout and horizon step  (Q x K x 2 calls)
  (b) scikit-learn predict, all Q rollouts batched per horizon step (K x 2 calls)
  (c) the fast posterior-mean path of selfid (cached weights, numpy kernel), batched
Prints p50 and p99 of each and the ratios a/c and b/c; then, for whole simulated traces,
the share of wall time spent in the MPC, in model fitting and in the plant.

    .venv/bin/python benchmarks/mpc_latency.py [--repeats 300]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from selfid_cli.core.model import Dataset, ManipulationModel, ModelParams
from selfid_cli.core.mpc import MPCParams, mpc_step
from selfid_cli.core.trajectory import segment_waypoints


class SklearnBatched:
    """The fitted model evaluated through scikit-learn's predict, one call per batch."""

    def __init__(self, m: ManipulationModel):
        self.m = m
        self.dims = m.dims

    def forward(self, U):
        return self.m.forward_.predict_sklearn(U)

    def inverse(self, dZ):
        return self.m.inverse_.predict_sklearn(dZ)


class SklearnPerRollout(SklearnBatched):
    """scikit-learn predict called once per rollout (row)."""

    def forward(self, U):
        return np.vstack([self.m.forward_.predict_sklearn(u[None]) for u in U])

    def inverse(self, dZ):
        return np.vstack([self.m.inverse_.predict_sklearn(d[None]) for d in dZ])


def fitted_model(n: int = 30, seed: int = 0) -> ManipulationModel:
    rng = np.random.default_rng(seed)
    U = rng.uniform(-1, 1, size=(n, 2))
    A = np.array([[0.2, -0.36], [-0.25, -0.25]])
    dZ = np.c_[U @ A.T + 0.05 * np.sin(3 * U), np.zeros(n)] + rng.normal(0, 0.1, size=(n, 3))
    return ManipulationModel(ModelParams()).fit(Dataset(U, dZ, ["explore"] * n), np.random.default_rng(seed))


def time_mpc(model, repeats: int, params: MPCParams) -> np.ndarray:
    W = segment_waypoints(np.array([0.0, 80.0]), np.array([3.0, 80.0]), 0.25)
    z = np.array([0.1, 80.05, 30.0])
    rng = np.random.default_rng(1)
    out = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        mpc_step(model, z, W, params, rng)
        out[i] = time.perf_counter() - t0
    return out


def trace_shares(n_traces: int) -> None:
    import tempfile

    from selfid_cli.config.run import load_run_config
    from selfid_cli.runs import plan as app

    cfg = load_run_config()
    tot = {"mpc": 0.0, "fit": 0.0, "plant": 0.0, "wall": 0.0}
    steps = 0
    with tempfile.TemporaryDirectory() as d:
        for i, (obj, traj) in enumerate([("orange_cube", "square"), ("pill_bottle", "triangle"),
                                         ("apple", "pi"), ("toy_airplane", "spiral"),
                                         ("mustard_bottle", "square")][:n_traces]):
            oc = app.trace(traj, f"{d}/s{i}", object=obj, initial=20, config=cfg, seed=i, create=True)
            m = oc.metrics
            tot["mpc"] += m["time_mpc_s"]
            tot["fit"] += m["time_fit_s"]
            tot["plant"] += m["time_plant_s"]
            tot["wall"] += m["wall_time_s"]
            steps += m["mpc_steps"]
    other = tot["wall"] - tot["mpc"] - tot["fit"] - tot["plant"]
    print(f"\nwhole traces ({n_traces}, 20 initial actions each, {steps} MPC steps): wall {tot['wall']:.2f} s")
    for k in ("mpc", "fit", "plant"):
        print(f"  {k:6s} {tot[k]:6.2f} s  {100 * tot[k] / tot['wall']:5.1f} %")
    print(f"  {'other':6s} {other:6.2f} s  {100 * other / tot['wall']:5.1f} %  (session files, MCAP log, bookkeeping)")
    print(f"  MPC per step {1e3 * tot['mpc'] / max(steps, 1):.3f} ms")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=300)
    ap.add_argument("--traces", type=int, default=5)
    args = ap.parse_args()
    model = fitted_model()
    params = MPCParams(Q=50, K=5, sigma=0.1)
    # warm up each path once
    for m in (SklearnPerRollout(model), SklearnBatched(model), model):
        time_mpc(m, 3, params)
    ta = time_mpc(SklearnPerRollout(model), max(20, args.repeats // 10), params)
    tb = time_mpc(SklearnBatched(model), args.repeats, params)
    tc = time_mpc(model, args.repeats * 10, params)
    print(f"one MPC step, Q={params.Q}, K={params.K}, 30 training points")
    print(f"{'path':42s} {'calls':>6s} {'p50 ms':>8s} {'p99 ms':>8s}")
    rows = [("(a) sklearn predict per rollout and step", 2 * params.Q * params.K, ta),
            ("(b) sklearn predict batched per step", 2 * params.K, tb),
            ("(c) fast path, batched per step", 2 * params.K, tc)]
    for name, calls, t in rows:
        print(f"{name:42s} {calls:6d} {np.percentile(t, 50) * 1e3:8.3f} {np.percentile(t, 99) * 1e3:8.3f}")
    a, b, c = (np.percentile(t, 50) for t in (ta, tb, tc))
    print(f"ratios of p50: a/c = {a / c:.0f}x, b/c = {b / c:.1f}x")
    if args.traces:
        trace_shares(args.traces)


if __name__ == "__main__":
    main()
