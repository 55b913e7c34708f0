import numpy as np
import pytest

from selfid_cli.core.model import Dataset, GPMap, ManipulationModel, ModelParams


def _smooth(X):
    return np.c_[np.sin(X[:, 0]) + 0.5 * X[:, 1], np.cos(X[:, 1]) * X[:, 0]]


@pytest.mark.parametrize("mean", ["constant", "affine"])
def test_gp_interpolates_its_training_data(rng, mean):
    X = rng.uniform(-1.5, 1.5, size=(25, 2))
    Y = _smooth(X)
    gp = GPMap(ModelParams(mean=mean, noise_bounds=(1e-8, 1e-2))).fit(X, Y, random_state=0)
    assert np.max(np.abs(gp.predict(X) - Y)) < 1e-2 * Y.std()


@pytest.mark.parametrize("mean", ["constant", "affine"])
def test_fast_path_equals_sklearn_predict(rng, mean):
    X = rng.uniform(-1, 1, size=(30, 2))
    Y = _smooth(X) + rng.normal(0, 0.05, size=(30, 2))
    gp = GPMap(ModelParams(mean=mean)).fit(X, Y, random_state=3)
    Xq = rng.uniform(-3, 3, size=(500, 2))
    fast, ref = gp.predict(Xq), gp.predict_sklearn(Xq)
    scale = np.abs(ref).max()
    assert np.max(np.abs(fast - ref)) <= 1e-9 * scale
    rel = np.abs(fast - ref) / np.maximum(np.abs(ref), 1e-300)
    assert np.quantile(rel, 0.99) <= 1e-9


def test_affine_mean_extrapolates_linearly_and_constant_mean_falls_back(rng):
    A = np.array([[0.3, -0.2], [0.25, 0.35]])
    X = rng.uniform(-1, 1, size=(20, 2))
    Y = X @ A.T + rng.normal(0, 0.01, size=(20, 2))
    aff = GPMap(ModelParams(mean="affine")).fit(X, Y, 0)
    const = GPMap(ModelParams(mean="constant")).fit(X, Y, 0)
    near, far = np.array([[3.0, -2.5]]), np.array([[60.0, -50.0]])
    assert aff.predict(near)[0] == pytest.approx((near @ A.T)[0], abs=0.05)
    assert np.linalg.norm(aff.predict(far)[0] - (far @ A.T)[0]) < 0.03 * np.linalg.norm(far @ A.T)
    # the plain GP reverts to its (constant) mean far from the data: a near-zero motion
    assert np.linalg.norm(const.predict(far)[0] - Y.mean(axis=0)) < 0.05 * np.linalg.norm(far @ A.T)


def test_manipulation_model_maps_both_ways(rng):
    A = np.array([[0.3, -0.2], [0.25, 0.35]])
    U = rng.uniform(-1, 1, size=(20, 2))
    dZ = np.c_[U @ A.T, rng.normal(0, 0.01, 20)]
    data = Dataset(U, dZ, ["explore"] * 20)
    m = ManipulationModel(ModelParams()).fit(data, np.random.default_rng(0))
    u = np.array([[0.4, -0.3]])
    assert m.forward(u)[0] == pytest.approx((u @ A.T)[0], abs=0.03)
    assert m.inverse(u @ A.T)[0] == pytest.approx(u[0], abs=0.05)
    assert m.dims == 2 and m.forward(u).shape == (1, 2)


def test_fitting_is_deterministic_given_the_generator(rng):
    U = rng.uniform(-1, 1, size=(15, 2))
    dZ = np.c_[np.sin(U), np.zeros(15)] + rng.normal(0, 0.02, (15, 3))
    data = Dataset(U, dZ, ["explore"] * 15)
    a = ManipulationModel(ModelParams()).fit(data, np.random.default_rng(7))
    b = ManipulationModel(ModelParams()).fit(data, np.random.default_rng(7))
    q = rng.normal(size=(5, 2))
    assert np.array_equal(a.inverse(q), b.inverse(q))


def test_a_saved_model_predicts_without_scikit_learn(tmp_path, rng):
    """Tracing with a saved model must not pay for importing scikit-learn (about 1.4 s)."""
    import subprocess
    import sys

    import joblib
    U = rng.uniform(-2, 2, (20, 2))
    model = ManipulationModel(ModelParams()).fit(Dataset(U, np.c_[U @ [[0.3, 0.1], [-0.2, 0.4]], np.zeros(20)],
                                                         ["explore"] * 20), rng)
    joblib.dump(model, tmp_path / "m.joblib")
    q = np.array([[0.5, -0.5]])
    code = ("import sys, joblib, numpy as np; m = joblib.load(sys.argv[1]); "
            "print(repr(m.forward(np.array([[0.5, -0.5]]))[0].tolist())); assert 'sklearn' not in sys.modules")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "m.joblib")], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert np.allclose(eval(out.stdout), model.forward(q)[0], rtol=0, atol=0)
