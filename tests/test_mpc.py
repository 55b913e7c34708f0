import numpy as np
import pytest

from selfid_cli.core.mpc import MPCParams, mpc_step
from selfid_cli.core.trajectory import segment_waypoints


class LinearModel:
    dims = 2

    def __init__(self, A):
        self.A = np.asarray(A, float)
        self.Ainv = np.linalg.inv(self.A)

    def forward(self, U):
        return U @ self.A.T

    def inverse(self, dZ):
        return dZ @ self.Ainv.T


A = np.array([[0.3, -0.2], [0.25, 0.35]])


def _drive(params, steps):
    model = LinearModel(A)
    z = np.array([0.0, 0.0])
    target = np.array([4.0, -3.0])
    W = segment_waypoints(z, target, 0.5)
    rng = np.random.default_rng(0)
    for i in range(steps):
        res = mpc_step(model, z, W, params, rng)
        z = z + A @ res.control
        if np.linalg.norm(z - target) < 0.05:
            return i + 1, 0.0
    return steps, float(np.linalg.norm(z - target))


def test_mpc_drives_a_known_linear_plant_to_its_target():
    steps, miss = _drive(MPCParams(), 30)
    assert miss == 0.0 and steps <= 15  # 5 mm in 0.5 mm waypoints: about one step per waypoint


def test_literal_alg3_aims_at_where_the_pom_already_is():
    # Read literally (aim_offset 0) the first control aims at w^{j*}, the POM itself: with small
    # noise it does not move; only large rollout noise makes progress, by random search.
    assert _drive(MPCParams(aim_offset=0, sigma=0.1, noise="std"), 100)[1] > 4.0
    steps, miss = _drive(MPCParams(aim_offset=0, sigma=0.1, noise="variance"), 300)
    assert miss == 0.0 and steps > 30


def test_rollouts_have_the_documented_shapes_and_cost():
    model = LinearModel(A)
    W = segment_waypoints(np.zeros(2), np.array([5.0, 0.0]), 0.5)
    res = mpc_step(model, np.zeros(2), W, MPCParams(Q=7, K=4), np.random.default_rng(1))
    assert res.rollouts_z.shape == (7, 5, 2) and res.rollouts_u.shape == (7, 4, 2)
    assert res.horizon == 4 and res.j_star == 0
    cost = np.linalg.norm(res.rollouts_z - W[:5][None], axis=-1).sum(axis=1)
    assert np.allclose(cost, res.costs)
    assert res.best == int(np.argmin(res.costs))
    assert np.array_equal(res.control, res.rollouts_u[res.best, 0])


def test_horizon_shrinks_at_the_end_of_the_segment():
    model = LinearModel(A)
    W = segment_waypoints(np.zeros(2), np.array([2.0, 0.0]), 0.5)  # M = 5
    res = mpc_step(model, np.array([1.5, 0.0]), W, MPCParams(K=5), np.random.default_rng(1))
    assert res.j_star == 3 and res.horizon == 1  # L = min(K, M - j*) with 1-based j* = 4
    res = mpc_step(model, np.array([2.2, 0.0]), W, MPCParams(K=5), np.random.default_rng(1))
    assert res.horizon == 1  # at w^M: one step toward it rather than no control at all


def test_same_seed_same_control_and_noise_scale():
    model = LinearModel(A)
    W = segment_waypoints(np.zeros(2), np.array([3.0, 1.0]), 0.5)
    a = mpc_step(model, np.zeros(2), W, MPCParams(), np.random.default_rng(5))
    b = mpc_step(model, np.zeros(2), W, MPCParams(), np.random.default_rng(5))
    c = mpc_step(model, np.zeros(2), W, MPCParams(), np.random.default_rng(6))
    assert np.array_equal(a.control, b.control) and not np.array_equal(a.control, c.control)
    # xi ~ N(0, sigma^2) for noise='std', N(0, sigma) for 'variance'
    for noise, expected in (("std", 0.2), ("variance", np.sqrt(0.2))):
        p = MPCParams(Q=4000, K=1, sigma=0.2, noise=noise, aim_offset=0)
        r = mpc_step(model, np.zeros(2), W, p, np.random.default_rng(0))
        base = model.inverse((W[0] - np.zeros(2))[None])[0]
        assert np.std(r.rollouts_u[:, 0] - base) == pytest.approx(expected, rel=0.05)


def test_bounds_clip_rollout_controls():
    model = LinearModel(A)
    W = segment_waypoints(np.zeros(2), np.array([30.0, 0.0]), 5.0)
    lo, hi = np.array([-0.5, -0.5]), np.array([0.5, 0.5])
    res = mpc_step(model, np.zeros(2), W, MPCParams(), np.random.default_rng(0), bounds=(lo, hi))
    assert np.all(res.rollouts_u >= lo - 1e-12) and np.all(res.rollouts_u <= hi + 1e-12)
    free = mpc_step(model, np.zeros(2), W, MPCParams(clip_to_bounds=False), np.random.default_rng(0), bounds=(lo, hi))
    assert np.abs(free.rollouts_u).max() > 0.5


def test_fast_path_gives_the_same_control_as_sklearn_predict():
    from selfid_cli.core.model import Dataset, ManipulationModel, ModelParams

    rng = np.random.default_rng(0)
    U = rng.uniform(-1, 1, size=(30, 2))
    dZ = np.c_[U @ A.T + 0.05 * np.sin(3 * U), np.zeros(30)] + rng.normal(0, 0.1, size=(30, 3))
    fast = ManipulationModel(ModelParams()).fit(Dataset(U, dZ, ["explore"] * 30), np.random.default_rng(1))

    class Sklearn:
        dims = 2

        def forward(self, X):
            return fast.forward_.predict_sklearn(X)

        def inverse(self, X):
            return fast.inverse_.predict_sklearn(X)

    W = segment_waypoints(np.zeros(2), np.array([3.0, -1.0]), 0.25)
    for seed in range(20):
        z = np.random.default_rng(100 + seed).normal(0, 0.3, 2)
        a = mpc_step(fast, z, W, MPCParams(), np.random.default_rng(seed))
        b = mpc_step(Sklearn(), z, W, MPCParams(), np.random.default_rng(seed))
        assert a.best == b.best
        assert np.allclose(a.control, b.control, rtol=1e-9, atol=1e-12)
        assert np.allclose(a.rollouts_z, b.rollouts_z, rtol=1e-9, atol=1e-9)


def test_scale_to_limit_keeps_each_rollout_controls_direction_within_the_step_limit():
    # a plant that needs large controls: the inverse model asks for far more than the limit
    model = LinearModel(0.05 * np.eye(2))
    W = segment_waypoints(np.zeros(2), np.array([3.0, 1.0]), 0.25)
    free = mpc_step(model, np.zeros(2), W, MPCParams(), np.random.default_rng(0))
    scaled = mpc_step(model, np.zeros(2), W, MPCParams(scale_to_limit=True), np.random.default_rng(0), limit=2.0)
    assert np.abs(free.rollouts_u).max() > 2.0
    assert np.abs(scaled.rollouts_u).max() <= 2.0 + 1e-12
    # every rollout's first control points where the unscaled one did (the same noise draws)
    a, b = free.rollouts_u[:, 0], scaled.rollouts_u[:, 0]
    cos = (a * b).sum(axis=1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
    assert np.allclose(cos, 1.0)
    # a per-actuator clip would have turned them: the ratio of the two entries changes
    clipped = np.clip(a, -2.0, 2.0)
    assert not np.allclose(clipped[:, 1] / clipped[:, 0], a[:, 1] / a[:, 0])
