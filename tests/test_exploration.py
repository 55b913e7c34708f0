import numpy as np
import pytest

from selfid_cli.core.exploration import density_control, local_density, random_controls


def test_random_controls_are_uniform_in_the_box(rng):
    U = random_controls(rng, 2000, 0.7, 2)
    assert U.shape == (2000, 2)
    assert U.min() >= -0.7 and U.max() <= 0.7
    assert abs(U.mean()) < 0.03 and U.std() == pytest.approx(0.7 / np.sqrt(3), rel=0.05)


def test_mirrored_controls_come_in_opposite_pairs(rng):
    U = random_controls(rng, 7, 1.0, 2, mirrored=True)
    assert np.allclose(U[0::2][:3], -U[1::2])
    assert np.allclose(U[:6].sum(axis=0), 0.0)
    assert np.abs(U).max() <= 1.0


def test_eq4_picks_the_sparsest_point():
    dZ = np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.12], [3.0, 3.0], [0.2, 0.1]])
    rho = local_density(dZ)
    assert int(np.argmin(rho)) == 3
    assert rho[3] == pytest.approx(1.0 / np.linalg.norm([2.8, 2.9]))


def test_eq5_is_the_midpoint_of_the_sparsest_and_its_neighbour():
    U = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.5, 0.5], [0.2, 0.2]])
    dZ = np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.12], [3.0, 3.0], [0.2, 0.1]])
    u_s, p, p2 = density_control(U, dZ)
    assert (p, p2) == (3, 4)
    assert u_s == pytest.approx([0.35, 0.35])


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_spread_controls_sum_to_zero_span_the_plane_and_never_repeat(n):
    from selfid_cli.core.exploration import spread_controls
    for seed in range(20):
        U = spread_controls(np.random.default_rng(seed), n, 2.0, 2)
        assert U.shape == (n, 2) and np.all(np.abs(U) <= 2.0 + 1e-12)
        assert np.allclose(U.sum(axis=0), 0.0, atol=1e-12)  # the tendons end where they started
        assert np.min(np.linalg.norm(U, axis=1)) >= 1.0 - 1e-12  # each at least l / 2
        if n >= 3:
            assert np.linalg.matrix_rank(U, tol=1e-6) == 2
        assert all(not np.allclose(U[i], U[i + 1]) for i in range(n - 1))


def test_a_tour_returns_the_targets_and_rarely_reverses_an_actuator():
    from selfid_cli.core.exploration import random_controls, tour_controls
    rng = np.random.default_rng(0)
    us = tour_controls(rng, 16, 2.0, 2, pairs=4)
    assert us.shape == (16, 2) and np.all(np.abs(us) <= 2.0)
    sums = np.cumsum(us, axis=0)
    assert np.allclose(sums[7], 0) and np.allclose(sums[15], 0)  # back after every set of 4 pairs

    def reversals(u):
        return int((np.sign(u[1:]) * np.sign(u[:-1]) < 0).sum())
    mirrored = random_controls(np.random.default_rng(0), 16, 2.0, 2, mirrored=True)
    assert reversals(us) <= 2 * 2 * 2 < reversals(mirrored)  # twice per actuator per tour, vs every step
    assert tour_controls(np.random.default_rng(1), 7, 2.0, 2).shape == (7, 2)
    assert np.array_equal(tour_controls(np.random.default_rng(5), 10, 1.0, 2), tour_controls(np.random.default_rng(5), 10, 1.0, 2))
