"""The hand statistics on small synthetic hands whose answers are known by construction."""

import numpy as np
import pytest

from selfid_cli.calibrate.series import Series, concat, typical_step
from selfid_cli.calibrate.stats import STATISTICS, hand_stats, noise_floor

A = np.array([[0.3, 0.1], [-0.1, 0.25]])  # mm per typical step


def _walk(u, step, gain=None, noise=0.0, seed=0, **kw) -> Series:
    """A hand that moves dz = step(i, v, z) per step; measured with Gaussian noise."""
    rng = np.random.default_rng(seed)
    s = typical_step(u) if np.any(u) else 1.0
    z = np.zeros((len(u) + 1, 2))
    for i, ui in enumerate(u):
        z[i + 1] = z[i] + step(i, ui / s, z[i])
    return Series.from_path(u, z + rng.normal(0, noise, z.shape), **kw)


def _linear(i, v, z):
    return A @ v


def test_typical_step_is_the_median_of_the_largest_component():
    u = np.array([[0.01, 0.0], [0.01, -0.02], [0.0, 0.0], [-0.01, 0.005]])
    assert typical_step(u) == pytest.approx(0.01)


def test_noise_at_rest_and_from_constant_controls():
    rest = _walk(np.zeros((2000, 2)), _linear, noise=0.03, seed=1)
    sx, sy, src = noise_floor(rest)
    assert src == "rest" and sx == pytest.approx(0.03, rel=0.08) and sy == pytest.approx(0.03, rel=0.08)
    steady = _walk(np.tile([[2.0, 1.0]], (2000, 1)), _linear, noise=0.05, seed=2)
    sx, sy, src = noise_floor(steady)
    assert src == "constant-control" and sx == pytest.approx(0.05, rel=0.08)
    assert hand_stats(steady)["response_mm"] == pytest.approx(np.linalg.norm(A @ [1, 0.5]) / np.linalg.norm([1, 0.5]),
                                                              rel=0.05)


def _blocks(pattern, n):
    return np.concatenate([np.tile(p, (n, 1)) for p in pattern])


def test_a_known_lag_after_reversal():
    # the first step after a reversal goes on the old way at half speed, the second stops dead
    u = _blocks([[1, 0], [-1, 0]] * 10, 6) * 0.01
    s = typical_step(u)

    def lagged(i, v, z):
        rev = i > 0 and (u[i] @ u[i - 1]) < 0
        rev2 = i > 1 and (u[i - 1] @ u[i - 2]) < 0
        old = A @ (u[i - 1] / s) if i else 0
        return 0.5 * old if rev else (0.0 * v[:1].repeat(2) if rev2 else A @ v)

    st = hand_stats(_walk(u, lagged, noise=0.001))
    assert st["reversals"] == 19
    assert st["continuation"] == pytest.approx(0.5, abs=0.02)
    assert st["steps_to_reverse"] == 3
    assert st["travel_to_reverse"] == pytest.approx(0.5, abs=0.03)
    assert st["motion_lost"] == pytest.approx((1 + 0.5) + 1 + 0, abs=0.05)
    ideal = hand_stats(_walk(u, _linear, noise=0.001))
    assert ideal["continuation"] == pytest.approx(-1, abs=0.02) and ideal["steps_to_reverse"] == 1
    assert ideal["motion_lost"] == pytest.approx(0, abs=0.05)


@pytest.mark.parametrize("back_gain", [1.0, 0.6, 0.0])
def test_a_known_return_ratio(back_gain):
    rng = np.random.default_rng(3)
    legs = []
    for _ in range(15):
        w, n = rng.uniform(-1, 1, 2), int(rng.integers(1, 4))
        w /= np.abs(w).max()
        legs += [np.tile(w, (n, 1)), np.tile(-w, (n, 1))]
    u = np.concatenate(legs)
    out = np.concatenate([[+1] * len(leg) if k % 2 == 0 else [-1] * len(leg) for k, leg in enumerate(legs)])
    st = hand_stats(_walk(u, lambda i, v, z: A @ v * (1.0 if out[i] > 0 else back_gain), noise=0.0005))
    assert st["out_backs"] == 15
    assert st["return_ratio"] == pytest.approx(1 - back_gain, abs=0.02)
    # noise comparable to the motion: given the noise floor, an exact return's miss is corrected
    noisy = _walk(u, lambda i, v, z: A @ v * (1.0 if out[i] > 0 else back_gain), noise=0.04, seed=8)
    uncorrected = hand_stats(noisy, noise_mm=0.0)["return_ratio"]
    corrected = hand_stats(noisy, noise_mm=0.04)["return_ratio"]
    assert corrected <= uncorrected
    if back_gain == 1.0:
        assert corrected < 0.5 * uncorrected


def test_slips_and_jumps_are_counted():
    rng = np.random.default_rng(4)
    u = rng.uniform(-1, 1, (1000, 2))
    slip_at = set(rng.choice(1000, 10, replace=False).tolist())
    st = hand_stats(_walk(u, lambda i, v, z: A @ v + (np.array([3.0, 0]) if i in slip_at else 0), noise=0.01))
    moving = (np.abs(u / typical_step(u)).max(axis=1) >= 0.5).sum()
    assert st["jump_pct"] == pytest.approx(1.0)
    assert st["slip_pct"] == pytest.approx(100 * sum(np.abs(u[i] / typical_step(u)).max() >= 0.5 for i in slip_at)
                                           / moving, abs=0.15)
    assert hand_stats(_walk(u, _linear, noise=0.01))["slip_pct"] == 0


def test_drift_under_held_controls():
    u = np.concatenate([np.tile([[1.0, 0.0]], (5, 1)), np.zeros((40, 2))] * 4)
    t = np.arange(len(u)) * 0.1
    st = hand_stats(_walk(u, lambda i, v, z: A @ v if v.any() else np.array([0.006, -0.008]), noise=0.002, t=t))
    assert st["drift_mm_per_step"] == pytest.approx(0.01, rel=0.1)
    assert st["drift_mm_per_s"] == pytest.approx(0.1, rel=0.1)


def test_grasp_losses_per_100_steps():
    u = np.ones((50, 2))
    parts = [_walk(u, _linear, ends={0: end}) for end in ("lost", "ok", "stopped", "lost")]
    st = hand_stats(concat(parts))
    assert st["grasp_loss_per_100"] == pytest.approx(1.0) and st["stops_per_100"] == pytest.approx(0.5)


def test_predictability_of_a_linear_hand_from_varied_and_from_constant_first_actions():
    rng = np.random.default_rng(5)
    varied = rng.uniform(-1, 1, (60, 2))
    st = hand_stats(_walk(varied, _linear, noise=0.002))
    assert st["predict_k10"] > 0.8 and st["predict_k30"] > 0.95
    scripted = _walk(varied, _linear, noise=0.002, phase=np.array(["script"] * len(varied)))
    assert np.isnan(hand_stats(scripted)["predict_k10"])  # a scripted session is no run
    blocky = np.concatenate([np.tile([[1.0, 1.0]], (30, 1)), rng.uniform(-1, 1, (30, 2))])
    assert hand_stats(_walk(blocky, _linear, noise=0.002))["predict_k30"] < 0.5


def test_the_gain_spread_across_the_workspace():
    rng = np.random.default_rng(6)
    u = rng.uniform(-1, 1, (3000, 2))
    # a walk that stays near the origin (a spring back), so the grid covers both halves
    uniform = hand_stats(_walk(u, lambda i, v, z: A @ v - 0.05 * z, noise=0.001))
    varied = hand_stats(_walk(u, lambda i, v, z: A @ v * max(0.2, 1 + 0.6 * z[0]) - 0.05 * z, noise=0.001))
    assert uniform["gain_cv"] < 0.15 < 0.3 < varied["gain_cv"]  # the walk keeps |x| < 1.5 mm
    # per step, the gain varies with the direction too (A is not a rotation): the spread is larger
    assert uniform["step_gain_cv"] > uniform["gain_cv"]


def test_exploration_motion_fraction():
    rng = np.random.default_rng(7)
    u = rng.uniform(-1, 1, (1200, 2))
    u[:400] = 0  # held: the noise floor at rest
    u[400:800] *= 0.01  # explore steps too small to move the object over the noise
    phase = np.array(["script"] * 400 + ["explore"] * 800)
    st = hand_stats(_walk(u, lambda i, v, z: A @ u[i], noise=0.01, phase=phase))
    assert st["explore_moving"] == pytest.approx(0.5, abs=0.02)  # pure noise passes on ~1 %


def test_every_statistic_is_named_and_empty_data_gives_nan():
    st = hand_stats(Series(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2))))
    assert set(st) == set(STATISTICS)
    assert np.isnan(st["noise_mm"]) and np.isnan(st["return_ratio"])
