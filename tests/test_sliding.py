"""Online learning's sliding window: the factor loses the dropped point (core/sliding.py), the
rows seen are kept incrementally (core/online.py), the dataset grows in place (core/dataset.py);
each against what it replaces: a fresh Cholesky factor, a fresh posterior, the rows chosen from
scratch."""

import copy
import dataclasses

import numpy as np
import pytest

from selfid_cli.config.run import VARIANTS
from selfid_cli.core.model import Dataset, GPMap, ManipulationModel
from selfid_cli.core.online import LearningParams, OnlineLearner
from selfid_cli.core.records import Phase
from selfid_cli.core.sliding import CholeskyWindow, rank_one_update


def _kernel(X: np.ndarray, noise: float = 1e-2) -> np.ndarray:
    d2 = ((X[:, None, :] - X[None, :, :]) ** 2).sum(-1)
    return np.exp(-0.5 * d2) + noise * np.eye(len(X))


def test_a_rank_one_update_is_the_factor_of_the_updated_matrix():
    rng = np.random.default_rng(0)
    for m in (1, 2, 5, 40):
        A = rng.normal(size=(m, m))
        L = np.linalg.cholesky(A @ A.T + 0.1 * np.eye(m))
        v = rng.normal(size=m) * 3
        want = np.linalg.cholesky(L @ L.T + np.outer(v, v))
        assert np.allclose(rank_one_update(L, v), want, rtol=0, atol=1e-12 * np.abs(want).max())


def test_thousands_of_slides_stay_at_rounding_from_a_fresh_factor():
    """2000 points dropped (from anywhere: the front, as a full window does, or the middle, as a
    forgotten point is) and as many appended: the factor equals a fresh Cholesky of the kernel."""
    rng = np.random.default_rng(1)
    X = rng.uniform(-2, 2, (60, 2))
    w = CholeskyWindow(np.linalg.cholesky(_kernel(X)))
    for step in range(2000):
        i = 0 if step % 3 else int(rng.integers(len(X)))
        w.remove(i)
        X = np.delete(X, i, axis=0)
        x = rng.uniform(-2, 2, (1, 2))
        assert w.append(np.exp(-0.5 * ((X - x) ** 2).sum(1)), 1.0 + 1e-2)
        X = np.vstack([X, x])
    want = np.linalg.cholesky(_kernel(X))
    assert np.max(np.abs(w.L - want)) <= 1e-12 * np.abs(want).max()
    B = rng.normal(size=(len(X), 3))
    assert np.allclose(w.solve(B), np.linalg.solve(_kernel(X), B), rtol=1e-10, atol=0)
    # a point duplicating one in the window: not positive definite without the noise, refused
    w2 = CholeskyWindow(np.linalg.cholesky(_kernel(X, 1e-12)))
    assert not w2.append(np.exp(-0.5 * ((X - X[3]) ** 2).sum(1)), 1.0 + 1e-12 - 1e-3)
    assert len(w2) == len(X)


@pytest.mark.parametrize("mean", ["constant", "affine"])
def test_sliding_the_posterior_equals_conditioning_afresh(monkeypatch, mean):
    """Above SLIDE_MIN (here: always) a window slid 400 times, a point dropped and one appended
    each step, gives the posterior of a recompute on the same points, to 1e-9 of the prediction."""
    monkeypatch.setattr(GPMap, "SLIDE_MIN", 0)
    params = dataclasses.replace(VARIANTS["default"].model, mean=mean)
    rng = np.random.default_rng(3)
    U = rng.uniform(-2, 2, (500, 2))
    dZ = np.hstack([U @ np.array([[0.3, -0.2], [0.25, 0.35]]).T + 0.05 * np.sin(3 * U[:, ::-1]), np.zeros((500, 1))])
    dZ += rng.normal(0, 0.02, dZ.shape)

    def rows(idx):
        return Dataset(U[idx], dZ[idx], ["explore"] * len(idx))

    idx = list(range(80))
    m = ManipulationModel(params).fit(rows(idx[:20]), np.random.default_rng(0)).condition(rows(idx))
    Uq = rng.uniform(-2.5, 2.5, (100, 2))
    for new in range(80, 480):
        drop = 20 if new % 5 else int(rng.integers(len(idx)))  # the window's oldest, or any (forgetting)
        idx = idx[:drop] + idx[drop + 1:] + [new]
        m.condition(rows(idx), appended=1, removed=[drop])
    assert m.forward_._window is not None  # the sliding path ran
    fresh = copy.deepcopy(m).condition(rows(idx))
    for got, want in ((m.forward(Uq), fresh.forward(Uq)), (m.inverse(Uq / 3), fresh.inverse(Uq / 3))):
        assert np.max(np.abs(got - want)) <= 1e-9 * np.abs(want).max()
    assert np.allclose(m.forward_.L_, fresh.forward_.L_, rtol=0, atol=1e-10)
    assert np.allclose(m.forward_std(Uq), fresh.forward_std(Uq), rtol=1e-7, atol=1e-12)


def _active_from_scratch(learner: OnlineLearner, data: Dataset) -> list[int]:
    """The rows seen as the code before chose them: a pass over the whole dataset."""
    mpc = [i for i, p in enumerate(data.phase) if p == Phase.MPC and i not in learner.forgotten]
    keep = set(mpc[-learner.params.window:])
    return [i for i, p in enumerate(data.phase) if i not in learner.forgotten and (p != Phase.MPC or i in keep)]


@pytest.mark.parametrize("forget", [False, True])
def test_the_rows_seen_are_the_ones_chosen_from_scratch(forget):
    """Exploratory, adapting and MPC rows interleaved, the window full most of the time, points
    forgotten (an MPC row forgotten inside the window lets an older one back in): after every step
    the rows kept incrementally are those a full pass chooses, and the model is what
    conditioning afresh on them gives (to rounding; bit for bit below SLIDE_MIN)."""
    params = VARIANTS["default"].model
    rng = np.random.default_rng(5)
    learner = OnlineLearner(LearningParams(online=True, window=12, forget=forget, forget_mm=0.05, recent=4),
                            params.pom_dims)
    data = Dataset.empty(2)
    for _ in range(10):
        u = rng.uniform(-2, 2, 2)
        data.add(u, np.r_[0.3 * u + rng.normal(0, 0.02, 2), 0.0], Phase.EXPLORE)
    model = ManipulationModel(params).fit(data, np.random.default_rng(0))
    forgot = 0
    for step in range(150):
        if step % 40 == 39:  # an update: adapting points, then a fit on the rows seen
            for _ in range(3):
                data.add(rng.uniform(-2, 2, 2), np.r_[rng.normal(0, 0.3, 2), 0.0], Phase.ADAPT)
            model = ManipulationModel(params).fit(learner.training_data(data), np.random.default_rng(step))
        u = rng.uniform(-2, 2, 2)
        gain = 0.3 if step < 70 else -0.3  # the hand changes: surprises, and forgetting
        forgot += learner.after_step(data, model, u, np.r_[gain * u + rng.normal(0, 0.02, 2), 0.0], rng)[0]
        assert learner.active(data).tolist() == _active_from_scratch(learner, data)
        fresh = copy.deepcopy(model).condition(learner.training_data(data))
        assert np.allclose(model.forward_.alpha_, fresh.forward_.alpha_, rtol=1e-9, atol=1e-12)
        assert np.array_equal(model.inverse_.alpha_, fresh.inverse_.alpha_)  # 22 rows: recomputed, bit for bit
    assert (forgot > 0) == forget
    assert len(data) == 10 + 150 + 9


def test_the_dataset_grows_in_place_without_changing_what_was_read():
    U0 = np.zeros((2, 2))
    d = Dataset(U0, np.zeros((2, 3)), ["explore", "explore"])
    phases0 = d.phase
    first = []
    for k in range(100):
        d.add(np.full(2, k), np.full(3, -k), Phase.MPC)
        first.append(d.U)
    assert len(d) == 102 and d.U.shape == (102, 2) and d.dZ.shape == (102, 3) and len(d.phase) == 102
    assert d.U[:, 0].tolist() == [0, 0, *range(100)] and d.dZ[-1].tolist() == [-99] * 3
    assert all(len(a) == k + 3 and a[-1, 0] == k for k, a in enumerate(first))  # earlier views unchanged
    assert not U0.any() and phases0 == ["explore", "explore"]  # the arrays and list given are not written into
    d.U = np.ones((102, 2))  # set from outside: the next point goes after these rows
    d.add(np.zeros(2), np.zeros(3), Phase.MPC)
    assert d.U.shape == (103, 2) and d.U[:102].all() and not d.U[102].any()
