"""The local manipulation models Gamma: u -> dz and Gamma^-1: dz -> u (Sec. III, IV-A).

Both are Gaussian-process regressors, scikit-learn's model, fitted on the same dataset D with domain
and codomain swapped. Kernel, for each map::

    ConstantKernel * RBF(anisotropic) + WhiteKernel      on standardized inputs and targets

* anisotropic RBF: the two controls (and the two motion axes) have different sensitivities,
  one length scale per input lets the GP find that from ~20 points;
* WhiteKernel: POM noise (0.1 mm) and actuator quantization make dz noisy; without a noise
  term the GP interpolates the noise and its inverse map gets wild between points;
* ConstantKernel: the signal amplitude, fitted;
* inputs standardized by the training data's spread and targets normalized (normalize_y), so
  the hyperparameter bounds mean the same thing for every object and unit choice;
* a few optimizer restarts (default 3), seeded from the caller's Generator: with so few points
  the marginal likelihood has several local optima.

One GP per map with a kernel shared by its outputs: with 20-30 points there is too little data
to fit separate hyperparameters per output, and it halves fitting time.

``mean="affine"`` (default variant) fits an affine least-squares map first and the GP on its
residual, so the model extrapolates linearly outside the data instead of falling back to the
mean (a near-zero control for Gamma^-1). ``mean="constant"`` is the paper's plain GPR.

``predict`` is a fast posterior-mean path: cached weights, the kernel evaluated with numpy on the
fitted hyperparameters; it equals scikit-learn's ``predict`` to rounding (tested). The fit is
scikit-learn's GaussianProcessRegressor computed without its object machinery (core/gpfit.py: the
same hyperparameters, factor and weights bit for bit, about 10x faster at 20 points), so no
command imports scikit-learn unless ``model.fitter: sklearn`` asks for it; a saved model holds
the fast path's arrays and not a regressor, so tracing with a saved model needs numpy alone.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Literal

import numpy as np

from selfid_cli.core.dataset import Dataset
from selfid_cli.core.gpfit import JITTER, fit_rbf_gp, fit_sklearn, kernel_object, normalize_y
from selfid_cli.core.params import ParamError, param, params

if TYPE_CHECKING:
    from selfid_cli.core.bordered import BorderedSolve
    from selfid_cli.core.sliding import CholeskyWindow


@params
class ModelParams:
    """How Gamma and Gamma^-1 are fitted."""

    mean: Literal["constant", "affine"] = param(
        default="affine", help="GP prior mean: 'constant' (paper: plain GPR) or 'affine' (GP on the residual of a least-squares affine fit)")
    fitter: Literal["selfid", "sklearn"] = param(
        default="selfid", help="who fits the hyperparameters: 'selfid' (core/gpfit.py) or 'sklearn' (GaussianProcessRegressor; same numbers, slower)")
    restarts: int = param(default=3, help="optimizer restarts of the GP marginal likelihood (at most 100: each is a full L-BFGS-B run)", ge=0, le=100)
    pom_dims: Literal[2, 3] = param(
        default=2, help="POM coordinates modelled: 2 (x, y: the plane the object moves in) or 3 (x, y, z as in the paper's R^3)")
    length_scale_bounds: tuple[float, float] = param(
        default=(0.5, 100.0), help="RBF length-scale bounds, in standard deviations of the training inputs (20 points cannot resolve less)", gt=0)
    noise_bounds: tuple[float, float] = param(default=(1e-3, 1.0), help="WhiteKernel noise-level bounds, in variances of the normalized targets", gt=0)

    def __post_init__(self) -> None:
        for name in ("length_scale_bounds", "noise_bounds"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ParamError(name, f"the lower bound {lo} must be below the upper bound {hi}")


class GPMap:
    """A GP regression map R^n_in -> R^n_out with an optional affine prior mean.

    Learned state (set by ``fit``): ``x_mean_``, ``x_scale_``, ``B_`` (affine coefficients,
    (n_in + 1, n_out), zeros for a constant mean), ``gp_`` (scikit-learn's GPR, with ``fitter: sklearn``) and the
    cached fast-path weights ``alpha_``, ``Xs_train_``, ``inv_ls_``, ``amp_``, ``y_mean_``, ``y_std_``.
    """

    amp_: float
    inv_ls_: np.ndarray
    noise_: float
    _Kinv: np.ndarray | None
    _L: np.ndarray | None = None  # class defaults: a model saved in format 2 has neither
    _bordered: BorderedSolve | None = None
    _window: CholeskyWindow | None = None

    def __init__(self, params: ModelParams):
        self.params = params

    def _mean_and_residual(self, Xs: np.ndarray, Y: np.ndarray) -> np.ndarray:
        """The prior mean's coefficients ``B_`` (affine least squares, or zero) and the residual."""
        n, n_in = Xs.shape
        A = np.hstack([Xs, np.ones((n, 1))])
        if self.params.mean == "affine":
            # ridge-regularized least squares (tiny ridge: well-posed with few points)
            reg = 1e-6 * np.eye(n_in + 1)
            reg[-1, -1] = 0.0
            self.B_ = np.linalg.solve(A.T @ A + reg, A.T @ Y)
        else:
            self.B_ = np.zeros((n_in + 1, Y.shape[1]))
        return Y - A @ self.B_

    def fit(self, X: np.ndarray, Y: np.ndarray, random_state: int, warm: GPMap | None = None) -> GPMap:
        """Fit the hyperparameters (marginal likelihood) and the posterior (``params.fitter``:
        ``selfid``'s own fit, core/gpfit.py, or scikit-learn's; the same numbers).

        ``warm``: start the optimizer from that map's hyperparameters (with ``params.restarts``
        further random starts as usual)."""
        X = np.asarray(X, dtype=float)
        Y = np.asarray(Y, dtype=float)
        n, n_in = X.shape
        self.x_mean_ = X.mean(axis=0)
        scale = X.std(axis=0)
        self.x_scale_ = np.where(scale > 1e-12, scale, 1.0)
        Xs = (X - self.x_mean_) / self.x_scale_
        R = self._mean_and_residual(Xs, Y)
        amp, ls, noise = (1.0, np.ones(n_in), 1e-2) if warm is None else \
            (warm.amp_, 1.0 / warm.inv_ls_, float(np.clip(warm.noise_, *self.params.noise_bounds)))
        ls = np.clip(ls, *self.params.length_scale_bounds)
        if self.params.fitter == "sklearn":
            fit, self.gp_ = fit_sklearn(Xs, R, amp=amp, length_scale=ls, noise=noise, params=self.params,
                                        random_state=random_state)
        else:
            fit = fit_rbf_gp(Xs, R, amp=amp, length_scale=ls, noise=noise, params=self.params,
                             random_state=random_state)
        self._fit_Xs, self._fit_R = Xs, R  # for predict_sklearn's reference regressor; not saved
        self.amp_ = fit.amp
        self.inv_ls_ = 1.0 / np.atleast_1d(np.asarray(fit.length_scale, dtype=float))
        self.noise_ = fit.noise
        self._set_cholesky(np.asarray(fit.L, dtype=float))
        self._set_posterior(Xs, np.asarray(fit.alpha).reshape(n, -1), np.atleast_1d(fit.y_mean),
                            np.atleast_1d(fit.y_std))
        return self

    def _set_posterior(self, Xs: np.ndarray, alpha: np.ndarray, y_mean: np.ndarray, y_std: np.ndarray) -> None:
        self.alpha_ = alpha
        self.Xs_train_ = Xs
        self.Xl_train_ = Xs * self.inv_ls_
        self.y_mean_ = np.asarray(y_mean, dtype=float)
        self.y_std_ = np.asarray(y_std, dtype=float)
        self.n_out_ = alpha.shape[1]
        self._Kinv = None  # for predictive variances, made when first asked for
        self._fold()

    # -- the posterior with fixed hyperparameters (no optimization): cheap enough for every step --
    # Up to EXTEND_MIN points a posterior is recomputed with numpy (O(n^3), about 0.2 ms a map at
    # the online window's 50 points, and nothing beyond numpy is imported). Above it an extension
    # is O(n^2) a point (core/bordered.py, which imports scipy's BLAS and LAPACK), and above
    # SLIDE_MIN a point dropped as well is taken out of the factor (core/sliding.py), O(n^2);
    # both thresholds are where the incremental update starts to beat the recompute
    # (benchmarks/online_learning.py, docs/performance.md).
    EXTEND_MIN = 64
    SLIDE_MIN = 80

    @property
    def L_(self) -> np.ndarray:
        """The lower Cholesky factor of K + (noise + jitter) I on the training inputs, (n, n)."""
        if self._L is None:
            if self._window is not None:  # after a slide
                self._L = self._window.L
            elif self._bordered is not None:  # after an extension: unpacked when asked for
                self._L = self._bordered.L()
            else:  # a model saved in format 2: the factor in a padded Fortran buffer
                self._L = np.ascontiguousarray(self.__dict__.pop("_Lbuf")[: self._n, : self._n])
        return self._L

    def _set_cholesky(self, L: np.ndarray) -> None:
        self._L = np.ascontiguousarray(L)
        self._n = len(L)
        self._bordered = None  # the packed factor, made by the first extension above EXTEND_MIN
        self._window = None    # the factor under removals, made by the first slide above SLIDE_MIN

    def _kernel(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """The RBF part of the fitted kernel between standardized inputs, (len(A), len(B))."""
        a, b = A * self.inv_ls_, B * self.inv_ls_
        d2 = (a * a).sum(axis=1)[:, None] + (b * b).sum(axis=1)[None, :] - 2.0 * a @ b.T
        return self.amp_ * np.exp(-0.5 * np.maximum(d2, 0.0))

    def condition(self, X: np.ndarray, Y: np.ndarray) -> GPMap:
        """The posterior on (X, Y) with the fitted hyperparameters and input standardization:
        what scikit-learn gives with the fitted kernel and no optimizer (tested); numpy alone."""
        Xs = (np.asarray(X, dtype=float) - self.x_mean_) / self.x_scale_
        R = self._mean_and_residual(Xs, np.asarray(Y, dtype=float))
        K = self._kernel(Xs, Xs)
        K[np.diag_indices_from(K)] += self.noise_ + JITTER  # the white noise, and sklearn's jitter
        self._set_cholesky(np.linalg.cholesky(K))
        y_mean, y_std = normalize_y(R)
        alpha = np.linalg.solve(K, (R - y_mean) / y_std)
        self._set_posterior(Xs, alpha, y_mean, y_std)
        return self

    def extend(self, X: np.ndarray, Y: np.ndarray, X_new: np.ndarray) -> GPMap:
        """``condition`` on (X, Y) when X is the current training inputs plus the rows ``X_new``
        at its end: O(n^2) a row above EXTEND_MIN points (core/bordered.py: the factor extended,
        not recomputed), a recompute below. Equal to ``condition`` to rounding (tests/test_gpfit.py)."""
        X = np.asarray(X, dtype=float)
        Y = np.asarray(Y, dtype=float)
        if len(X) <= self.EXTEND_MIN:
            return self.condition(X, Y)
        Xn = (np.asarray(X_new, dtype=float) - self.x_mean_) / self.x_scale_
        Xs = np.vstack([self.Xs_train_, Xn])
        n = len(self.Xs_train_)
        C = np.hstack([Y, Xs, np.ones((len(Xs), 1))])  # G is K^-1 of these columns
        if self._bordered is None:
            from selfid_cli.core.bordered import BorderedSolve
            self._bordered = BorderedSolve(self.L_, C[:n])
        bordered = self._bordered

        def weights(R: np.ndarray, y_mean: np.ndarray, y_std: np.ndarray) -> np.ndarray:
            self._n, self._L, self._window = len(Xs), None, None
            d, G = Y.shape[1], bordered.G
            return (G[:, :d] - G[:, d:-1] @ self.B_[:-1] - G[:, -1:] * (self.B_[-1] + y_mean)[None, :]) / y_std
        return self._grown(X, Y, Xs, n, lambda k, kappa, m: bordered.append(k, kappa, C[m]), weights)

    def slide(self, X: np.ndarray, Y: np.ndarray, removed: list[int], appended: int) -> GPMap:
        """``condition`` on (X, Y) when X is the current training inputs without the rows at the
        positions ``removed`` and with ``appended`` rows at its end: the factor updated in O(n^2)
        above SLIDE_MIN points (core/sliding.py), a recompute below. Equal to ``condition`` to
        rounding (tests/test_sliding.py)."""
        if not removed:
            return self.extend(X, Y, np.asarray(X)[len(X) - appended:])
        X = np.asarray(X, dtype=float)
        Y = np.asarray(Y, dtype=float)
        if len(X) <= self.SLIDE_MIN:
            return self.condition(X, Y)
        from selfid_cli.core.sliding import CholeskyWindow
        if self._window is None:
            self._window = CholeskyWindow(self.L_)
        for i in sorted(removed, reverse=True):
            self._window.remove(i)
        Xs = np.vstack([np.delete(self.Xs_train_, removed, axis=0),
                        (X[len(X) - appended:] - self.x_mean_) / self.x_scale_])
        window = self._window

        def weights(R: np.ndarray, y_mean: np.ndarray, y_std: np.ndarray) -> np.ndarray:
            self._n, self._L, self._bordered = len(Xs), window.L, None
            return window.solve((R - y_mean) / y_std)
        return self._grown(X, Y, Xs, len(Xs) - appended, lambda k, kappa, m: window.append(k, kappa), weights)

    def _grown(self, X: np.ndarray, Y: np.ndarray, Xs: np.ndarray, start: int,
               append: Callable[[np.ndarray, float, int], bool],
               weights: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]) -> GPMap:
        """The tail ``extend`` and ``slide`` share: the rows of Xs from ``start`` on bordered into
        the factor (``append(k, kappa, m)``; False for a point that duplicates old ones to
        rounding: recomputed with ``condition`` then), and the posterior on Xs, its weights
        ``weights(R, y_mean, y_std)`` from the updated factor."""
        kappa = self.amp_ + self.noise_ + JITTER
        for m in range(start, len(Xs)):
            if not append(self._kernel(Xs[:m], Xs[m:m + 1])[:, 0], kappa, m):
                return self.condition(X, Y)  # a point that duplicates old ones to rounding
        R = self._mean_and_residual(Xs, Y)
        y_mean, y_std = normalize_y(R)
        self._set_posterior(Xs, weights(R, y_mean, y_std), y_mean, y_std)
        return self

    def predict_std(self, X: np.ndarray) -> np.ndarray:
        """The posterior standard deviation of the mean at X, (m,) per input, in the targets'
        units (the largest over outputs): how little the data say about X."""
        if self._Kinv is None:
            Linv = np.linalg.inv(self.L_)
            self._Kinv = Linv.T @ Linv
        Xs = (np.asarray(X, dtype=float) - self.x_mean_) / self.x_scale_
        Ks = self._kernel(self.Xs_train_, Xs)                       # (n, m)
        var = self.amp_ - ((self._Kinv @ Ks) * Ks).sum(axis=0)      # normalized units
        return np.sqrt(np.maximum(var, 0.0)) * float(self.y_std_.max())

    def _fold(self) -> None:
        """Fold standardization, length scales, amplitude and target normalization into a few
        arrays, so ``predict`` is a handful of numpy calls. With a = (x - mean) / scale / ls / sqrt(2)
        and t_j the training inputs alike: -|a - t_j|^2 / 2 in the original units becomes
        2 a.t_j - |a|^2 - |t_j|^2, and

            y = exp(a @ T2 - |a|^2 + tn) @ W + x @ B + c
        """
        r = 1.0 / np.sqrt(2.0)
        s = self.inv_ls_ / self.x_scale_ * r
        self._s = s
        self._o = self.x_mean_ * s
        T = self.Xl_train_ * r
        self._T2 = 2.0 * T.T                          # (n_in, n)
        self._tn = -(T * T).sum(axis=1)               # (n,)
        self._W = self.alpha_ * (self.amp_ * self.y_std_)[None, :]
        self._B = self.B_[:-1] / self.x_scale_[:, None]
        self._c = self.B_[-1] - (self.x_mean_ / self.x_scale_) @ self.B_[:-1] + self.y_mean_

    def _affine(self, Xs: np.ndarray) -> np.ndarray:
        return Xs @ self.B_[:-1] + self.B_[-1]

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Posterior mean at X, a float array (m, n_in) -> (m, n_out); the fast path (``_fold``)."""
        a = X * self._s
        a -= self._o
        e = a @ self._T2
        e += self._tn
        a *= a
        e -= np.add.reduce(a, axis=1, keepdims=True)  # what .sum(axis=1) does, without its Python layer
        np.exp(e, out=e)
        out = e @ self._W
        out += X @ self._B
        out += self._c
        return out

    def __getstate__(self) -> dict:
        # what is saved: the fast path's arrays, not the scikit-learn regressor (whose unpickling
        # would import scikit-learn, about 1.4 s, into every command that only predicts)
        state = self.__dict__.copy()
        state.pop("gp_", None)
        state.pop("_fit_R", None)
        state.pop("_fit_Xs", None)
        state["_L"] = self.L_.copy()
        state.pop("_Lbuf", None)
        state["_bordered"] = state["_Kinv"] = state["_window"] = None  # remade when needed
        return state

    def predict_sklearn(self, X: np.ndarray) -> np.ndarray:
        """Posterior mean through scikit-learn's ``predict`` (the reference for the fast path) of
        the map as fitted; only on a map fitted in this process."""
        if not hasattr(self, "gp_"):
            if not hasattr(self, "_fit_R"):
                raise ValueError("the scikit-learn regressor is not saved with a model: fit it in this process")
            from sklearn.gaussian_process import GaussianProcessRegressor

            kernel = kernel_object(self.amp_, 1.0 / self.inv_ls_, self.noise_, self.params)
            self.gp_ = GaussianProcessRegressor(kernel=kernel, normalize_y=True, optimizer=None).fit(
                self._fit_Xs, self._fit_R)
        Xs = (np.asarray(X, dtype=float) - self.x_mean_) / self.x_scale_
        resid = np.asarray(self.gp_.predict(Xs)).reshape(len(Xs), -1)
        return self._affine(Xs) + resid

    def describe(self) -> dict:
        return {"amplitude": self.amp_, "length_scales": (1.0 / self.inv_ls_ * self.x_scale_).tolist(),
                "noise": self.noise_, "mean": self.params.mean}


class ManipulationModel:
    """Gamma (u -> dz) and Gamma^-1 (dz -> u), fitted on the same dataset (Alg. 2 line 13).

    dz has ``params.pom_dims`` coordinates (the leading ones of the POM motion, mm).
    ``FORMAT``: the saved model's format (2: the fast path's arrays only, no scikit-learn object;
    3: the Cholesky factor saved as a plain array; format 2 files load as before).
    """

    FORMAT = 3
    forward_: GPMap
    inverse_: GPMap

    def __init__(self, params: ModelParams):
        self.params = params

    def fit(self, data: Dataset, rng: np.random.Generator, warm: ManipulationModel | None = None) -> ManipulationModel:
        """Fit both maps: hyperparameters and posterior (``warm``: start from its hyperparameters)."""
        if len(data) < 2:
            raise ValueError("fitting needs at least 2 data points")
        dZ = data.dZ[:, : self.params.pom_dims]
        seeds = rng.integers(0, 2**31 - 1, size=2)
        self.forward_ = GPMap(self.params).fit(data.U, dZ, int(seeds[0]), warm.forward_ if warm else None)
        self.inverse_ = GPMap(self.params).fit(dZ, data.U, int(seeds[1]), warm.inverse_ if warm else None)
        self.n_points_ = len(data)
        self.control_dim_ = data.U.shape[1]
        self.format_ = self.FORMAT
        return self

    def condition(self, data: Dataset, appended: int = 0, removed: list[int] | None = None) -> ManipulationModel:
        """Both maps' posteriors on ``data`` with their hyperparameters kept (no optimization).
        ``appended``/``removed``: data is the current training data without the rows at the
        positions ``removed`` and with ``appended`` rows at its end, so the Cholesky factors are
        updated (GPMap.slide) instead of recomputed."""
        dZ = data.dZ[:, : self.params.pom_dims]
        removed = removed or []
        if (appended or removed) and self.n_points_ - len(removed) + appended == len(data):
            self.forward_.slide(data.U, dZ, removed, appended)
            self.inverse_.slide(dZ, data.U, removed, appended)
        else:
            self.forward_.condition(data.U, dZ)
            self.inverse_.condition(dZ, data.U)
        self.n_points_ = len(data)
        return self

    def forward_std(self, U: np.ndarray) -> np.ndarray:
        """How uncertain Gamma is at controls U (m, C): posterior std of the predicted motion, mm, (m,)."""
        return self.forward_.predict_std(np.asarray(U, dtype=float))

    @property
    def dims(self) -> int:
        return self.params.pom_dims

    def forward(self, U: np.ndarray) -> np.ndarray:
        """Gamma: controls (m, C) -> predicted POM motions (m, dims), mm."""
        return self.forward_.predict(np.asarray(U, dtype=float))

    def inverse(self, dZ: np.ndarray) -> np.ndarray:
        """Gamma^-1: desired POM motions (m, dims) mm -> controls (m, C)."""
        return self.inverse_.predict(np.asarray(dZ, dtype=float))

    def describe(self) -> dict:
        return {"points": self.n_points_, "forward": self.forward_.describe(), "inverse": self.inverse_.describe()}
