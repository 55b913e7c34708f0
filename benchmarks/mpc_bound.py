"""How far one MPC step (Alg. 3, core/mpc.py over the fast GP path, core/model.py) is from its
arithmetic bound: its floating-point operations counted from the code, priced at this machine's
rates measured in the same run (one BLAS thread), against the step's measured time.

Counted per step (Q rollouts, horizon L, C controls, D modelled POM coordinates, n training
points): each horizon step calls Gamma^-1 (D -> C) and Gamma (C -> D) on all Q rollouts at once,
and one call of ``GPMap.predict`` on m rows, n_in inputs, n_out outputs is

    matrix products   2 m n_in n  (a @ T2)  +  2 m n n_out  (e @ W)  +  2 m n_in n_out  (x @ B)
    exps              m n
    elementwise       2 m n  (the two broadcasts onto e)  +  4 m n_in  +  2 m n_out

plus, per step, L Q C normal draws and O(Q L (C + D)) elementwise work in mpc_step itself
(clipping, the rollout sums, the cost of Eq. 9). Rates, the fastest of several runs: a 1000 x
1000 matrix product (GFLOP/s), np.exp and np.add in place on 10^5 doubles (the size of the
n = 2000 step's kernel matrix, 50 x 2000, in cache), Generator.normal of as many draws. The
bound is the sum of each count over its rate; "measured / bound" is how many times slower the
step (its median) runs than its arithmetic at those rates. Beside it, the time of the step's
2 L predict calls alone and of one call, to show where the rest goes, and the step's fixed
cost: the same step with one rollout (Q = 1), whose numpy calls are the same ones, each on 1/Q
of the data -- what no faster arithmetic takes off.

    .venv/bin/python benchmarks/mpc_bound.py [--quick] [--sizes 20,2000]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # this checkout's selfid_cli

import numpy as np  # noqa: E402

from selfid_cli.config.run import VARIANTS  # noqa: E402
from selfid_cli.core.model import Dataset, ManipulationModel  # noqa: E402
from selfid_cli.core.mpc import MPCParams, mpc_step  # noqa: E402
from selfid_cli.core.trajectory import segment_waypoints  # noqa: E402
from selfid_cli.runs.threads import one_thread  # noqa: E402

A = np.array([[0.3, -0.2], [0.25, 0.35]])


def data(n: int, seed: int = 0) -> Dataset:
    """A smooth nonlinear map as in benchmarks/online_learning.py: dz = A u + curvature, 0.02 mm noise."""
    rng = np.random.default_rng(seed)
    U = rng.uniform(-2, 2, (n, 2))
    dz = U @ A.T + 0.05 * np.sin(U[:, ::-1])
    return Dataset(U, np.hstack([dz + rng.normal(0, 0.02, dz.shape), np.zeros((n, 1))]), ["explore"] * n)


def best(f, reps: int) -> float:
    """The fastest of ``reps`` calls, s (the rate a quiet moment of this machine gives)."""
    t = np.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        t = min(t, time.perf_counter() - t0)
    return t


class _rates:
    call = 0.0  # the time of one numpy call on a single double (its fixed cost), set by rates()
    underflow = 0.0  # exps per second where the result underflows (arguments below about -708)


def rates(quick: bool) -> dict[str, float]:
    """Operations per second: matrix-product flops, exps, elementwise adds, normal draws."""
    rng = np.random.default_rng(0)
    N = 1000
    a, b = rng.standard_normal((N, N)), rng.standard_normal((N, N))
    x = rng.standard_normal(10**5)  # the size of the n = 2000 step's kernel matrix (50 x 2000)
    y = rng.standard_normal(10**5)
    reps = 3 if quick else 10
    one, one_out = np.ones(1), np.ones(1)
    _rates.call = best(lambda: np.add(one, one, out=one_out), reps * 500)  # a numpy call on one double, s
    low = rng.uniform(-2000.0, -709.0, x.size)  # exp's result underflows: its slow path
    _rates.underflow = x.size / best(lambda: np.exp(low, out=y), reps * 5)
    return {
        "matmul": 2 * N**3 / best(lambda: a @ b, reps),
        "exp": x.size / best(lambda: np.exp(x, out=y), reps * 50),
        "elementwise": x.size / best(lambda: np.add(x, y, out=y), reps * 50),
        "normal": x.size / best(lambda: rng.normal(0.0, 1.0, size=x.size), reps * 50),
    }


def counts(Q: int, L: int, C: int, D: int, n: int) -> dict[str, float]:
    """The operations of one MPC step, by kind (see the module docstring)."""
    out = {"matmul": 0.0, "exp": 0.0, "elementwise": 0.0, "normal": float(L * Q * C)}
    for n_in, n_out in ((D, C), (C, D)):  # Gamma^-1, then Gamma, at each horizon step
        m = Q
        out["matmul"] += L * (2 * m * n_in * n + 2 * m * n * n_out + 2 * m * n_in * n_out)
        out["exp"] += L * m * n
        out["elementwise"] += L * (2 * m * n + 4 * m * n_in + 2 * m * n_out)
    # mpc_step itself: the aim (Q D), the noise (Q C), clipping and headroom (4 Q C), the rollout
    # sum (Q D) per horizon step; the cost: differences, squares, sums, roots over Q (L+1) D
    out["elementwise"] += L * (2 * Q * D + 5 * Q * C) + 4 * Q * (L + 1) * D
    return out


def own_exp_rate(m: ManipulationModel, U: np.ndarray, dZ: np.ndarray, reps: int) -> float:
    """Exps per second on the arguments ``GPMap.predict`` takes at the step's inputs (both maps),
    repeated to 10^5 doubles: exp is far slower where its result underflows (arguments below
    about -708), which far-away training points give."""
    args = []
    for g, X in ((m.forward_, U), (m.inverse_, dZ)):
        a = X * g._s - g._o
        args.append((a @ g._T2 + g._tn - (a * a).sum(axis=1)[:, None]).ravel())
    x = np.resize(np.concatenate(args), 10**5)
    y = np.empty_like(x)
    return x.size / best(lambda: np.exp(x, out=y), reps)


def model(n: int) -> ManipulationModel:
    """Both maps with hyperparameters fitted on 20 points and the posterior on ``n``."""
    m = ManipulationModel(VARIANTS["default"].model).fit(data(20), np.random.default_rng(1))
    return m.condition(data(n)) if n != 20 else m


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--sizes", default="20,2000", help="training points of the models")
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    with one_thread():
        r = rates(args.quick)
        print("rates (one BLAS thread, the fastest of several runs): "
              f"matmul {r['matmul'] / 1e9:.2f} GFLOP/s, exp {r['exp'] / 1e6:.0f} M/s, "
              f"elementwise {r['elementwise'] / 1e6:.0f} M/s, normal {r['normal'] / 1e6:.0f} M/s; "
              f"one numpy call on a single double {_rates.call * 1e6:.2f} us; "
              f"exp where its result underflows {_rates.underflow / 1e6:.0f} M/s")
        p = MPCParams()
        Q, L = p.Q, p.K
        W = segment_waypoints(np.zeros(2), np.array([3.0, 0.0]), 0.1)  # long enough for the full horizon
        bounds = (np.full(2, -50.0), np.full(2, 50.0))
        print(f"{'n':>5s} {'matmul flops':>13s} {'exps':>8s} {'bound ms':>9s} {'step p50 ms':>12s} "
              f"{'measured / bound':>17s} {'2L predicts ms':>15s} {'one predict us':>15s} {'its bound us':>13s}")
        parts, gaps, owns, fixeds = [], [], [], []
        for n in sizes:
            m = model(n)
            C, D = 2, m.dims
            c = counts(Q, L, C, D, n)
            bound = sum(c[k] / r[k] for k in c)
            reps = (200 if n <= 200 else 40) * (1 if args.quick else 5)
            rng = np.random.default_rng(2)
            z = np.zeros(D)
            res = mpc_step(m, z, W, p, rng, bounds)
            assert res.horizon == L
            U = res.rollouts_u[:, 0].copy()  # controls where the step evaluates the models
            dZ = W[1] - res.rollouts_z[:, 0]  # and motions as its first inverse call asks for
            own = own_exp_rate(m, U, dZ, reps)  # exp on the arguments this step takes (may underflow: slower)
            bound_own = bound + c["exp"] / own - c["exp"] / r["exp"]
            step, calls, fixed = [], [], []
            p1 = dataclasses.replace(p, Q=1)
            for _ in range(reps):  # interleaved: load changes hit both alike
                t0 = time.perf_counter()
                mpc_step(m, z, W, p, rng, bounds)
                t1 = time.perf_counter()
                for _ in range(L):  # the step's 2 L model calls alone, on inputs of the same shapes
                    m.inverse(dZ)
                    m.forward(U)
                t2 = time.perf_counter()
                mpc_step(m, z, W, p1, rng, bounds)  # one rollout: the same numpy calls on 1/Q of the data
                step.append(t1 - t0)
                calls.append(t2 - t1)
                fixed.append(time.perf_counter() - t2)
            one = np.median(calls) / (2 * L)
            one_bound = ((2 * Q * C * n + 2 * Q * n * D + 2 * Q * C * D) / r["matmul"] + Q * n / r["exp"]
                         + (2 * Q * n + 4 * Q * C + 2 * Q * D) / r["elementwise"])
            p50 = float(np.median(step))
            parts.append(f"n = {n}: " + ", ".join(f"{k} {c[k] / r[k] * 1e6:.1f}" for k in c))
            gaps.append(f"n = {n}: {(p50 - bound) * 1e6:.0f} us = {(p50 - bound) / _rates.call:.0f} calls")
            f50 = float(np.median(fixed))
            fixeds.append(f"n = {n}: {f50 * 1e6:.0f} us with one rollout ({f50 / p50:.0%} of the step's time, "
                          f"{f50 / (p50 - bound):.0%} of its time above the bound); bound + that = "
                          f"{(bound + f50) * 1e3:.4f} ms against the step's {p50 * 1e3:.4f} ms")
            owns.append(f"n = {n}: exp {own / 1e6:.0f} M/s on the step's own arguments, bound {bound_own * 1e3:.4f} ms, "
                        f"measured / bound {p50 / bound_own:.1f}")
            print(f"{n:5d} {c['matmul']:13.3g} {c['exp']:8.3g} {bound * 1e3:9.4f} {p50 * 1e3:12.4f} "
                  f"{p50 / bound:17.1f} {np.median(calls) * 1e3:15.4f} {one * 1e6:15.1f} {one_bound * 1e6:13.2f}")
        print("the bound by kind of operation, us: " + "; ".join(parts))
        print("the step's time above its bound, in numpy calls' fixed cost (a call on one double): "
              + "; ".join(gaps))
        print("with exp priced on the arguments the step computes: " + "; ".join(owns))
        print("the step's fixed cost, measured: the same step with Q = 1 rollout (the same numpy calls, each on "
              "1/Q of the arithmetic): " + "; ".join(fixeds))


if __name__ == "__main__":
    main()
