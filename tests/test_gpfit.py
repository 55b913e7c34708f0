"""selfid's own GP fit (core/gpfit.py) against scikit-learn's, and the fixed-hyperparameter
posteriors (condition, extend) against a fresh solve."""

import copy
import dataclasses
import pickle

import numpy as np
import pytest
from scipy.spatial.distance import pdist

from selfid_cli.config.run import VARIANTS
from selfid_cli.core.gpfit import kernel_object
from selfid_cli.core.model import Dataset, GPMap, ManipulationModel, ModelParams


def _data(n: int, seed: int, dims: int = 3) -> Dataset:
    rng = np.random.default_rng(seed)
    U = rng.uniform(-2, 2, (n, 2))
    dz = U @ np.array([[0.3, -0.2], [0.25, 0.35]]).T + 0.05 * np.sin(3 * U[:, ::-1])
    dZ = np.hstack([dz, 0.02 * U[:, :1]])[:, :dims] if dims == 3 else dz
    return Dataset(U, np.hstack([dZ + rng.normal(0, 0.02, dZ.shape), np.zeros((n, 3 - dZ.shape[1]))]), ["explore"] * n)


def _same(a: GPMap, b: GPMap) -> bool:
    return (a.amp_ == b.amp_ and a.noise_ == b.noise_ and np.array_equal(a.inv_ls_, b.inv_ls_)
            and np.array_equal(a.L_, b.L_) and np.array_equal(a.alpha_, b.alpha_)
            and np.array_equal(a.y_std_, b.y_std_))


@pytest.mark.parametrize("variant", ["default", "paper"])  # affine mean, 2-D POM / constant mean, 3-D POM
def test_the_fit_equals_scikit_learns_bit_for_bit(variant):
    params = VARIANTS[variant].model
    ref_params = dataclasses.replace(params, fitter="sklearn")
    for n, seed in [(3, 0), (8, 1), (20, 2), (20, 3), (31, 4), (50, 5)]:
        data = _data(n, seed)
        ours = ManipulationModel(params).fit(data, np.random.default_rng(seed))
        ref = ManipulationModel(ref_params).fit(data, np.random.default_rng(seed))
        assert _same(ours.forward_, ref.forward_) and _same(ours.inverse_, ref.inverse_), (n, seed)
        # warm-started from the fitted hyperparameters, as a re-fit during a trace is
        ours2 = ManipulationModel(params).fit(data, np.random.default_rng(seed + 9), warm=ours)
        ref2 = ManipulationModel(ref_params).fit(data, np.random.default_rng(seed + 9), warm=ref)
        assert _same(ours2.forward_, ref2.forward_) and _same(ours2.inverse_, ref2.inverse_), (n, seed)


def test_the_fit_finds_different_optima_from_different_seeds():
    """The restarts do something: the comparison above is not between two fits that ignore them."""
    data = _data(12, 7)
    params = dataclasses.replace(VARIANTS["default"].model, restarts=0)
    a = ManipulationModel(params).fit(data, np.random.default_rng(0))
    b = ManipulationModel(VARIANTS["default"].model).fit(data, np.random.default_rng(0))
    assert not (_same(a.forward_, b.forward_) and _same(a.inverse_, b.inverse_))


def test_squared_distances_sum_as_pdist_does():
    from selfid_cli.core.gpfit import _Pairs
    rng = np.random.default_rng(0)
    for d in (1, 2, 3):
        for n in (2, 7, 40):
            X = rng.normal(size=(n, d)) * 10 ** rng.uniform(-2, 2)
            p = _Pairs(X)
            diff = X[p.i] - X[p.j]
            assert np.array_equal((diff ** 2).sum(axis=1), pdist(X, metric="sqeuclidean"))


@pytest.mark.parametrize("mean", ["constant", "affine"])
def test_condition_equals_scikit_learn_with_the_fitted_kernel(mean):
    from sklearn.gaussian_process import GaussianProcessRegressor
    data = _data(40, 11)
    g = GPMap(ModelParams(mean=mean)).fit(data.U[:20], data.dZ[:20, :2], random_state=0)
    g.condition(data.U, data.dZ[:, :2])
    Xs = (data.U - g.x_mean_) / g.x_scale_
    R = g._mean_and_residual(Xs, data.dZ[:, :2])
    ref = GaussianProcessRegressor(kernel_object(g.amp_, 1 / g.inv_ls_, g.noise_, g.params), normalize_y=True,
                                   optimizer=None).fit(Xs, R)
    Xq = np.random.default_rng(1).uniform(-3, 3, (200, 2))
    Xqs = (Xq - g.x_mean_) / g.x_scale_
    want = ref.predict(Xqs) + g._affine(Xqs)
    assert np.max(np.abs(g.predict(Xq) - want)) <= 1e-10 * np.abs(want).max()


@pytest.mark.parametrize("mean", ["constant", "affine"])
def test_extending_point_by_point_equals_a_fresh_posterior(mean):
    """Above EXTEND_MIN the factor is extended and the weights updated (bordered inverse); 150
    extensions one point at a time, and one of 5 points at once, stay at rounding from a
    recompute, both maps."""
    params = dataclasses.replace(VARIANTS["default"].model, mean=mean)
    data = _data(GPMap.EXTEND_MIN + 160, 3)
    m = ManipulationModel(params).fit(Dataset(data.U[:20], data.dZ[:20], data.phase[:20]), np.random.default_rng(0))
    Uq = np.random.default_rng(2).uniform(-2.5, 2.5, (100, 2))
    for n in range(21, GPMap.EXTEND_MIN + 156):
        m.condition(Dataset(data.U[:n], data.dZ[:n], data.phase[:n]), appended=1)
    assert m.forward_._bordered is not None  # the extension path ran
    n = GPMap.EXTEND_MIN + 160
    m.condition(data, appended=5)
    fresh = copy.deepcopy(m).condition(data)
    for got, want in ((m.forward(Uq), fresh.forward(Uq)), (m.inverse(Uq / 3), fresh.inverse(Uq / 3))):
        assert np.max(np.abs(got - want)) <= 1e-9 * np.abs(want).max()
    assert np.allclose(m.forward_.L_, fresh.forward_.L_, rtol=0, atol=1e-10)
    assert m.n_points_ == n


def test_a_model_saved_in_format_2_loads_and_predicts_alike():
    """tests/data/model_format2.joblib: a model saved by the code before format 3 (commit
    db4b2d7, the Cholesky factor in a padded Fortran buffer) with its predictions then."""
    from pathlib import Path

    import joblib
    saved = joblib.load(Path(__file__).parent / "data" / "model_format2.joblib")
    m = saved["model"]
    assert m.format_ == 2
    q = saved["query"]
    # to rounding: the file was saved with numpy 2.4, whose exp and matmul may round the last bit
    # otherwise than another numpy's (numpy 1.26 does)
    assert np.allclose(m.forward(q), saved["forward"], rtol=0, atol=1e-13)
    assert np.allclose(m.inverse(q / 3), saved["inverse"], rtol=0, atol=1e-13)
    # it keeps learning: conditioned on one point more it equals a fresh fit's posterior on them
    U, dZ = np.vstack([saved["U"], q[:1]]), np.vstack([saved["dZ"], [[0.1, -0.2, 0.0]]])
    more = Dataset(U, dZ, ["explore"] * len(U))
    fresh = copy.deepcopy(m)
    m.condition(more, appended=1)
    for g in (fresh.forward_, fresh.inverse_):
        g._L = g._bordered = None  # condition() needs no saved factor
    fresh.condition(more)
    assert np.allclose(m.forward(q), fresh.forward(q), rtol=0, atol=1e-12)
    assert pickle.loads(pickle.dumps(m)).forward(q).tolist() == m.forward(q).tolist()
