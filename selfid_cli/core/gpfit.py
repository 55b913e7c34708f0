"""Fitting the GP maps' hyperparameters without scikit-learn's object machinery.

The model's kernel is fixed: ``ConstantKernel * RBF(anisotropic) + WhiteKernel`` with
scikit-learn's ``GaussianProcessRegressor(normalize_y=True)`` and its L-BFGS-B optimizer with
restarts. scikit-learn spends most of a small fit outside the arithmetic: at 20 points one
evaluation of the log marginal likelihood costs about 0.8 ms, nearly all of it setting the
kernel's parameters through ``get_params``/``set_params`` and walking the kernel tree.

``fit_rbf_gp`` does the same computation with the same numpy and scipy calls in the same order
(the kernel matrix and its gradient as ``RBF``, ``ConstantKernel``, ``WhiteKernel``, ``Product``
and ``Sum`` build them; the likelihood and its gradient as ``log_marginal_likelihood``; the
restarts drawn from a ``RandomState`` as ``fit`` draws them; the same ``scipy.optimize.minimize``
call), so it returns the same hyperparameters, Cholesky factor and weights, bit for bit
(tests/test_gpfit.py compares them with scikit-learn's on many datasets; the sweeps' tables are
identical). Written against scikit-learn 1.9; tests/test_gpfit.py passes, bit for bit, with
scikit-learn 1.4.0 (numpy 1.26.4, scipy 1.11.4: the oldest pyproject allows), 1.4.2 and 1.6.1
(numpy 1.26.4), 1.5.2, 1.7.2, 1.8.0 and 1.9.1 (numpy 2.4.6, scipy 1.17.1).
``ModelParams.fitter = "sklearn"`` keeps scikit-learn's own fit available.
"""

from __future__ import annotations

import dataclasses

import numpy as np

JITTER = 1e-10  # GaussianProcessRegressor's default alpha, added to the kernel's diagonal
AMP_BOUNDS = (1e-3, 1e3)


@dataclasses.dataclass
class GPFit:
    """A fitted GP on standardized inputs: hyperparameters, the lower Cholesky factor of
    K + jitter, the weights on the normalized targets and the normalization."""

    amp: float
    length_scale: np.ndarray
    noise: float
    L: np.ndarray
    alpha: np.ndarray
    y_mean: np.ndarray
    y_std: np.ndarray


def normalize_y(Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """scikit-learn's normalize_y: the targets' mean and std per column, a zero std taken as 1."""
    y_std = np.std(Y, axis=0)
    return np.mean(Y, axis=0), np.where(y_std < 10 * np.finfo(y_std.dtype).eps, 1.0, y_std)


class _Pairs:
    """What does not change during a fit: the index pairs i < j of the n points in pdist's
    order, the diagonal, and the squared differences of the inputs per dimension (n, n, d)."""

    def __init__(self, X: np.ndarray):
        n = len(X)
        self.i, self.j = np.triu_indices(n, 1)
        self.diag = np.diag_indices(n)
        self.sq = (X[:, np.newaxis, :] - X[np.newaxis, :, :]) ** 2


def _kernel(X: np.ndarray, theta: np.ndarray, pairs: _Pairs, gradient: bool):
    """K + jitter (and dK/dtheta, (n, n, n_dims)) of Constant * RBF + White at
    log-hyperparameters theta, with scikit-learn's arithmetic: the squared distances of pdist
    (summed over the inputs in order, compared with pdist in tests/test_gpfit.py), the exp taken
    on the condensed distances, the products and sums of ``Product`` and ``Sum`` (adding the
    white kernel's zeros off the diagonal changes nothing)."""
    n, d = X.shape
    amp = np.exp(theta[0])
    ls = np.squeeze(np.exp(theta[1:1 + d])).astype(float)
    noise = np.exp(theta[1 + d])
    Xl = X / ls
    diff = Xl[pairs.i] - Xl[pairs.j]
    dists = (diff ** 2).sum(axis=1)
    e = np.exp(-0.5 * dists)
    Kr = np.empty((n, n))
    Kr[pairs.i, pairs.j] = e
    Kr[pairs.j, pairs.i] = e
    Kr[pairs.diag] = 1.0
    K = amp * Kr
    G = None
    if gradient:
        G = np.empty((n, n, d + 2))
        G[:, :, 0] = K  # d/dlog(amp): amp * Kr, before the diagonal's noise
    K[pairs.diag] += noise
    K[pairs.diag] += JITTER
    if G is None:
        return K, None
    if d == 1:
        D = np.zeros((n, n))
        D[pairs.i, pairs.j] = dists
        D[pairs.j, pairs.i] = dists
        G[:, :, 1] = (Kr * D) * amp
    else:
        Gr = pairs.sq / (ls**2)
        Gr *= Kr[..., np.newaxis]
        G[:, :, 1:1 + d] = Gr * amp
    G[:, :, 1 + d] = 0.0
    G[:, :, 1 + d][pairs.diag] = noise
    return K, G


def _neg_lml(theta: np.ndarray, X: np.ndarray, y: np.ndarray, pairs: _Pairs, lapack) -> tuple[float, np.ndarray]:
    """Minus the log marginal likelihood and its gradient (scikit-learn's, with eval_gradient:
    LAPACK's potrf and potrs as scipy.linalg's cholesky and cho_solve call them)."""
    potrf, potrs, eye = lapack
    K, G = _kernel(X, theta, pairs, gradient=True)
    L, info = potrf(K, lower=1, clean=1)
    if info > 0:
        return np.inf, -np.zeros_like(theta)
    alpha, _ = potrs(L, y, lower=1)
    lml_dims = -0.5 * np.einsum("ik,ik->k", y, alpha)
    lml_dims -= np.log(np.diag(L)).sum()
    lml_dims -= K.shape[0] / 2 * np.log(2 * np.pi)
    lml = lml_dims.sum(axis=-1)
    inner = alpha[:, np.newaxis, :] * alpha[np.newaxis, :, :]
    K_inv, _ = potrs(L, eye, lower=1)
    inner -= K_inv[..., np.newaxis]
    grad = 0.5 * np.einsum("ijl,jik->kl", inner, G).sum(axis=-1)
    return -lml, -grad


def fit_rbf_gp(X: np.ndarray, Y: np.ndarray, *, amp: float, length_scale: np.ndarray, noise: float, params,
               random_state: int) -> GPFit:
    """Maximize the marginal likelihood from the given start and ``restarts`` random ones, then
    the posterior: scikit-learn's ``GaussianProcessRegressor(kernel, normalize_y=True,
    n_restarts_optimizer=restarts, random_state=random_state).fit(X, Y)`` for the kernel
    ``ConstantKernel(amp, AMP_BOUNDS) * RBF(length_scale, length_scale_bounds) +
    WhiteKernel(noise, noise_bounds)``, the bounds and restarts from ``params`` (the model's
    ModelParams). X (n, d) and Y (n, m) as float arrays, m >= 1."""
    from scipy.linalg import cho_solve, cholesky
    from scipy.linalg.lapack import get_lapack_funcs
    from scipy.optimize import minimize
    X = np.asarray(X, dtype=np.float64)
    Y = np.asarray(Y, dtype=np.float64)
    d = X.shape[1]
    y_mean, y_std = normalize_y(Y)
    y = (Y - y_mean) / y_std
    ls = np.broadcast_to(np.asarray(length_scale, dtype=float), (d,))
    theta0 = np.hstack([np.log(np.hstack([amp])), np.log(np.hstack([ls])), np.log(np.hstack([noise]))])
    bounds = np.log(np.vstack([np.atleast_2d(AMP_BOUNDS)]
                              + [np.atleast_2d(params.length_scale_bounds)] * d
                              + [np.atleast_2d(params.noise_bounds)]))

    pairs = _Pairs(X)
    lapack = (*get_lapack_funcs(("potrf", "potrs"), (X,)), np.eye(len(X)))

    def run(start: np.ndarray) -> tuple[np.ndarray, float]:
        res = minimize(_neg_lml, start, args=(X, y, pairs, lapack), method="L-BFGS-B", jac=True, bounds=bounds)
        return res.x, res.fun

    optima = [run(theta0)]
    rs = np.random.RandomState(random_state)
    for _ in range(params.restarts):
        optima.append(run(rs.uniform(bounds[:, 0], bounds[:, 1])))
    theta = optima[int(np.argmin([f for _, f in optima]))][0]
    K, _ = _kernel(X, theta, pairs, gradient=False)
    L = cholesky(K, lower=True, check_finite=False)
    alpha = cho_solve((L, True), y, check_finite=False)
    return GPFit(float(np.exp(theta[0])), np.exp(theta[1:1 + d]), float(np.exp(theta[1 + d])),
                 L, alpha, y_mean, y_std)


def kernel_object(amp: float, length_scale: np.ndarray, noise: float, params):
    """The same kernel as a scikit-learn object (``params``: the model's ModelParams)."""
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
    return (ConstantKernel(amp, AMP_BOUNDS)
            * RBF(length_scale=length_scale, length_scale_bounds=params.length_scale_bounds)
            + WhiteKernel(noise, noise_level_bounds=params.noise_bounds))


def fit_sklearn(X: np.ndarray, Y: np.ndarray, *, amp: float, length_scale: np.ndarray, noise: float, params,
                random_state: int):
    """scikit-learn's own fit of the same GP (``fitter: sklearn``, the reference): the fit and the
    fitted regressor."""
    import warnings

    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor
    gp = GaussianProcessRegressor(kernel=kernel_object(amp, length_scale, noise, params), normalize_y=True,
                                  n_restarts_optimizer=params.restarts, random_state=random_state)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        gp.fit(X, Y)
    k = gp.kernel_
    fit = GPFit(float(k.k1.k1.constant_value), np.atleast_1d(np.asarray(k.k1.k2.length_scale, dtype=float)),
                float(k.k2.noise_level), np.asarray(gp.L_), np.asarray(gp.alpha_),
                np.atleast_1d(gp._y_train_mean), np.atleast_1d(gp._y_train_std))
    return fit, gp
