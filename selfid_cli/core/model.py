"""The local manipulation models Gamma: u -> dz and Gamma^-1: dz -> u (Sec. III, IV-A).

Both are Gaussian-process regressors (scikit-learn) fitted on the same dataset D with domain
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
fitted hyperparameters; it equals scikit-learn's ``predict`` to rounding (tested). scikit-learn
does the fitting and is imported only then: a saved model holds the fast path's arrays and not
the scikit-learn regressor, so tracing with a saved model needs numpy alone.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable
from typing import Literal

import numpy as np

from selfid_cli.core.params import ParamError, param, params


@params
class ModelParams:
    """How Gamma and Gamma^-1 are fitted."""

    mean: Literal["constant", "affine"] = param(
        default="affine", help="GP prior mean: 'constant' (paper: plain GPR) or 'affine' (GP on the residual of a least-squares affine fit)")
    restarts: int = param(default=3, help="optimizer restarts of the GP marginal likelihood", ge=0)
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


@dataclasses.dataclass
class Dataset:
    """D = {(u_i, dz_i)}: executed controls U (P, C) in action units and observed POM motions
    dZ (P, 3) in mm, with the phase of each point ('explore' or 'adapt').

    ``listener(u, dz, phase)``, if set, hears of every point as it is added (a session records
    them as they are made); a copy has none."""

    U: np.ndarray
    dZ: np.ndarray
    phase: list[str]
    listener: Callable[[np.ndarray, np.ndarray, str], None] | None = dataclasses.field(
        default=None, compare=False, repr=False)

    @classmethod
    def empty(cls, C: int, dims: int = 3) -> Dataset:
        return cls(np.zeros((0, C)), np.zeros((0, dims)), [])

    def __len__(self) -> int:
        return len(self.U)

    def add(self, u: np.ndarray, dz: np.ndarray, phase: str) -> None:
        self.U = np.vstack([self.U, np.asarray(u, dtype=float)[None, :]])
        self.dZ = np.vstack([self.dZ, np.asarray(dz, dtype=float)[None, :]])
        self.phase = [*self.phase, phase]
        if self.listener is not None:
            self.listener(self.U[-1], self.dZ[-1], phase)

    def copy(self) -> Dataset:
        return Dataset(self.U.copy(), self.dZ.copy(), list(self.phase))

    def to_arrays(self) -> dict:
        return {"U": self.U.copy(), "dZ": self.dZ.copy(), "phase": np.array(self.phase, dtype=str)}

    @classmethod
    def from_arrays(cls, arrays: dict) -> Dataset:
        return cls(np.asarray(arrays["U"], dtype=float), np.asarray(arrays["dZ"], dtype=float),
                   [str(p) for p in arrays["phase"]])


class GPMap:
    """A GP regression map R^n_in -> R^n_out with an optional affine prior mean.

    Learned state (set by ``fit``): ``x_mean_``, ``x_scale_``, ``B_`` (affine coefficients,
    (n_in + 1, n_out), zeros for a constant mean), ``gp_`` (the fitted scikit-learn GPR) and the
    cached fast-path weights ``alpha_``, ``Xs_train_``, ``inv_ls_``, ``amp_``, ``y_mean_``, ``y_std_``.
    """

    def __init__(self, params: ModelParams):
        self.params = params

    def fit(self, X: np.ndarray, Y: np.ndarray, random_state: int) -> GPMap:
        X = np.asarray(X, dtype=float)
        Y = np.asarray(Y, dtype=float)
        n, n_in = X.shape
        self.x_mean_ = X.mean(axis=0)
        scale = X.std(axis=0)
        self.x_scale_ = np.where(scale > 1e-12, scale, 1.0)
        Xs = (X - self.x_mean_) / self.x_scale_
        A = np.hstack([Xs, np.ones((n, 1))])
        if self.params.mean == "affine":
            # ridge-regularized least squares (tiny ridge: well-posed with few points)
            reg = 1e-6 * np.eye(n_in + 1)
            reg[-1, -1] = 0.0
            self.B_ = np.linalg.solve(A.T @ A + reg, A.T @ Y)
        else:
            self.B_ = np.zeros((n_in + 1, Y.shape[1]))
        R = Y - A @ self.B_
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
        kernel = (ConstantKernel(1.0, (1e-3, 1e3))
                  * RBF(length_scale=np.ones(n_in), length_scale_bounds=self.params.length_scale_bounds)
                  + WhiteKernel(1e-2, noise_level_bounds=self.params.noise_bounds))
        gp = GaussianProcessRegressor(kernel=kernel, normalize_y=True,
                                      n_restarts_optimizer=self.params.restarts, random_state=random_state)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            gp.fit(Xs, R)
        self.gp_ = gp
        k = gp.kernel_
        self.amp_ = float(k.k1.k1.constant_value)
        self.inv_ls_ = 1.0 / np.atleast_1d(np.asarray(k.k1.k2.length_scale, dtype=float))
        self.noise_ = float(k.k2.noise_level)
        alpha = gp.alpha_
        self.alpha_ = alpha.reshape(n, -1)
        self.Xs_train_ = Xs
        self.Xl_train_ = Xs * self.inv_ls_
        self.y_mean_ = np.atleast_1d(gp._y_train_mean).astype(float)
        self.y_std_ = np.atleast_1d(gp._y_train_std).astype(float)
        self.n_out_ = Y.shape[1]
        self._fold()
        return self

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
        e -= (a * a).sum(axis=1)[:, None]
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
        return state

    def predict_sklearn(self, X: np.ndarray) -> np.ndarray:
        """Posterior mean through scikit-learn's ``predict`` (the reference for the fast path);
        only on a map fitted in this process."""
        if not hasattr(self, "gp_"):
            raise ValueError("the scikit-learn regressor is not saved with a model: fit it in this process")
        Xs = (np.asarray(X, dtype=float) - self.x_mean_) / self.x_scale_
        resid = np.asarray(self.gp_.predict(Xs)).reshape(len(Xs), -1)
        return self._affine(Xs) + resid

    def describe(self) -> dict:
        return {"amplitude": self.amp_, "length_scales": (1.0 / self.inv_ls_ * self.x_scale_).tolist(),
                "noise": self.noise_, "mean": self.params.mean}


class ManipulationModel:
    """Gamma (u -> dz) and Gamma^-1 (dz -> u), fitted on the same dataset (Alg. 2 line 13).

    dz has ``params.pom_dims`` coordinates (the leading ones of the POM motion, mm).
    ``FORMAT``: the saved model's format (2: the fast path's arrays only, no scikit-learn object).
    """

    FORMAT = 2

    def __init__(self, params: ModelParams):
        self.params = params

    def fit(self, data: Dataset, rng: np.random.Generator) -> ManipulationModel:
        if len(data) < 2:
            raise ValueError("fitting needs at least 2 data points")
        dZ = data.dZ[:, : self.params.pom_dims]
        seeds = rng.integers(0, 2**31 - 1, size=2)
        self.forward_ = GPMap(self.params).fit(data.U, dZ, int(seeds[0]))
        self.inverse_ = GPMap(self.params).fit(dZ, data.U, int(seeds[1]))
        self.n_points_ = len(data)
        self.control_dim_ = data.U.shape[1]
        self.format_ = self.FORMAT
        return self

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
