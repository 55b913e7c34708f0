"""K^-1 C for a kernel matrix K that grows a row and a column at a time, in O(n^2) a point.

The lower Cholesky factor L of K is kept packed row by row -- which is LAPACK's column-major
packed storage of U = L^T -- in a buffer with room to grow: a new point appends a row, and BLAS's
packed triangular solve (tpsv) runs on it in place, copying nothing. With k the new point's
kernel column against the old points, kappa its own variance and s = kappa - k^T K^-1 k (the
Schur complement, l22^2), the bordered inverse gives K^-1 of every column C without solving
again::

    w = K^-1 k = L^-T (L^-1 k),   r = c_new - k^T G,   G <- [[G - w r / s], [r / s]]

(G = K^-1 C; two triangular solves and O(n c) a point). The GP maps keep G for the columns
[targets | inputs | 1], so the affine prior mean and the target normalization, which change with
every point, cost O(n) after it (core/model.py, ``GPMap.extend``).
"""

from __future__ import annotations

import numpy as np


class BorderedSolve:
    """The packed factor of K (n x n) and G = K^-1 C (n x c); ``append`` grows both by a point."""

    def __init__(self, L: np.ndarray, C: np.ndarray):
        from scipy.linalg.lapack import dpptrs
        n = len(L)
        self.n = n
        self._ap = np.empty(2 * max(n, 1) * (n + 1))  # twice the rows' room (doubling)
        self._ap[: n * (n + 1) // 2] = L[np.tril_indices(n)]
        self.G = dpptrs(n, self._ap[: n * (n + 1) // 2], np.asarray(C, dtype=float), lower=0)[0]

    def append(self, k: np.ndarray, kappa: float, c: np.ndarray) -> bool:
        """Border K with the column k (n,), the diagonal kappa and C with the row c (c,).
        False, and nothing changed, if the bordered K is not positive definite to rounding (a
        point that duplicates old ones): recompute then."""
        from scipy.linalg.blas import dtpsv
        n = self.n
        ap = self._ap[: n * (n + 1) // 2]
        l21 = dtpsv(n, ap, k, lower=0, trans=1)       # L l21 = k
        s = kappa - l21 @ l21
        if not s > 0.0:
            return False
        w = dtpsv(n, ap, l21, lower=0, trans=0)       # L^T w = l21: w = K^-1 k
        end = (n + 1) * (n + 2) // 2
        if end > len(self._ap):
            buf = np.empty(2 * end)
            buf[: len(ap)] = ap
            self._ap = buf
        self._ap[n * (n + 1) // 2: end - 1] = l21
        self._ap[end - 1] = np.sqrt(s)
        r = c - k @ self.G                            # c_new - k^T K^-1 C, per column
        self.G = np.vstack([self.G - np.outer(w, r / s), r[None, :] / s])
        self.n = n + 1
        return True

    def L(self) -> np.ndarray:
        """The lower Cholesky factor, unpacked (n, n)."""
        n = self.n
        L = np.zeros((n, n))
        L[np.tril_indices(n)] = self._ap[: n * (n + 1) // 2]
        return L
