"""A Cholesky factor that loses points as well as gaining them, in O(n^2) a point.

Online learning (core/online.py) keeps the models on a sliding window: each MPC step adds a
point and, once the window is full, drops the oldest. With L the lower factor of K (n x n) and
the point i removed, write L = [[L11, 0, 0], [l^T, l_ii, 0], [L31, v, L33]]: the factor of K
without row and column i is [[L11, 0], [L31, L33']] with L33' L33'^T = L33 L33^T + v v^T, a
rank-one *update* (never a downdate: always positive definite, no cancellation in the diagonal).
It is computed in product form (Gill, Golub, Murray and Saunders 1974, "Methods for modifying
matrix factorizations", the factor of I + p p^T): with p = L33^-1 v and beta_j = 1 + sum_{k<=j} p_k^2,

    L33' = L33 diag(d) + S diag(q),   d_j = sqrt(beta_j / beta_{j-1}),  q_j = p_j / sqrt(beta_j beta_{j-1}),

where S[:, j] = sum_{k>j} p_k L33[:, k] (a suffix sum): a triangular solve and a few passes over
the trailing block, O((n - i)^2) and no loop in Python. A point is appended by bordering
(l21 = L^-1 k, l22 = sqrt(kappa - l21 . l21)), O(n^2). The triangular solves are BLAS's and
LAPACK's (scipy), on the factor's C-ordered storage read as the Fortran-ordered upper factor
U = L^T, so nothing is copied. Equal to a fresh Cholesky factor to rounding after thousands of
slides (tests/test_sliding.py).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dtrtrs


def _solve_lower(L: np.ndarray, b: np.ndarray, trans: bool = False) -> np.ndarray:
    """L x = b (or L^T x = b with ``trans``) for a lower triangular, C-ordered L; b (n,) or (n, c)."""
    x, info = dtrtrs(L.T, b, lower=0, trans=0 if trans else 1)
    if info != 0:
        raise np.linalg.LinAlgError(f"dtrtrs: info {info}")
    return x


def rank_one_update(L: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The lower Cholesky factor of L L^T + v v^T (L lower, (m, m); v (m,)), product form."""
    m = len(L)
    if m == 0:
        return L.copy()
    p = _solve_lower(L, v)
    beta = 1.0 + np.cumsum(p * p)
    prev = np.empty(m)
    prev[0] = 1.0
    prev[1:] = beta[:-1]
    d = np.sqrt(beta / prev)
    q = p / np.sqrt(beta * prev)
    M = L * p[None, :]
    S = np.zeros((m, m))
    if m > 1:  # S[:, j] = sum over k > j of M[:, k]; zero above the diagonal as L is
        S[:, :-1] = np.cumsum(M[:, :0:-1], axis=1)[:, ::-1]
    S *= q[None, :]
    S += L * d[None, :]
    return S


class CholeskyWindow:
    """The lower Cholesky factor ``L`` (n x n) of a kernel matrix K under ``remove`` and ``append``."""

    def __init__(self, L: np.ndarray):
        self.L = np.array(L, dtype=float, order="C")

    def __len__(self) -> int:
        return len(self.L)

    def remove(self, i: int) -> None:
        """K without row and column i."""
        L, n = self.L, len(self.L)
        new = np.zeros((n - 1, n - 1))
        new[:i, :i] = L[:i, :i]
        new[i:, :i] = L[i + 1:, :i]
        new[i:, i:] = rank_one_update(L[i + 1:, i + 1:], L[i + 1:, i])
        self.L = new

    def append(self, k: np.ndarray, kappa: float) -> bool:
        """Border K with the column k (n,) and the diagonal kappa. False, and nothing changed, if
        the bordered K is not positive definite to rounding (a point duplicating old ones)."""
        n = len(self.L)
        l21 = _solve_lower(self.L, np.asarray(k, dtype=float)) if n else np.zeros(0)
        s = kappa - l21 @ l21
        if not s > 0.0:
            return False
        new = np.zeros((n + 1, n + 1))
        new[:n, :n] = self.L
        new[n, :n] = l21
        new[n, n] = np.sqrt(s)
        self.L = new
        return True

    def solve(self, B: np.ndarray) -> np.ndarray:
        """K^-1 B, B (n, c)."""
        return _solve_lower(self.L, _solve_lower(self.L, np.asarray(B, dtype=float)), trans=True)
