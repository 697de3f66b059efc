"""Clamped cubic B-splines on uniform knots over normalised time s = t / T in [0, 1].

A profile with n control points c (n >= 4) is q(s) = sum_j N_j(s) c_j. Because the basis is
a partition of unity with non-negative weights, q(s) lies in the convex hull of the
control points for all s: bounds on the control points bound the profile for all time
(used for joint limits). Derivatives in time: qd = N'(s) c / T, qdd = N''(s) c / T^2.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

DEGREE = 3


def knots(n_ctrl: int) -> np.ndarray:
    """Clamped uniform knot vector on [0, 1] for n_ctrl cubic control points, (n_ctrl + 4,)."""
    if n_ctrl < DEGREE + 1:
        raise ValueError(f"a cubic B-spline needs at least 4 control points, got {n_ctrl}")
    inner = np.linspace(0.0, 1.0, n_ctrl - DEGREE + 1)
    return np.concatenate([[0.0] * DEGREE, inner, [1.0] * DEGREE])


def _de_boor(t: np.ndarray, s: np.ndarray, ell: np.ndarray, m: int) -> np.ndarray:
    """(len(s), DEGREE + 1): the m-th derivatives of the nonzero basis functions
    N_{ell-3..ell} at s, t[ell] <= s < t[ell+1]: scipy's _deBoor_D (the recursion of
    de Boor, its "derivative" steps for the last m degrees), vectorised over s in the same
    floating-point operations, so that the values are scipy's bit for bit (the solutions
    follow IPOPT's path, which round-off changes: docs/findings/seeds.md)."""
    k = DEGREE
    h = np.zeros((len(s), k + 1))
    h[:, 0] = 1.0
    for j in range(1, k + 1):
        hh = h[:, :j].copy()
        h[:, 0] = 0.0
        for n in range(1, j + 1):
            xb, xa = t[ell + n], t[ell + n - j]
            same = xb == xa
            d = np.where(same, 1.0, xb - xa)
            if j <= k - m:
                w = hh[:, n - 1] / d
                h[:, n - 1] = np.where(same, h[:, n - 1], h[:, n - 1] + w * (xb - s))
                h[:, n] = np.where(same, 0.0, w * (s - xa))
            else:
                w = j * hh[:, n - 1] / d
                h[same, m] = 0.0  # scipy's own reset where two knots coincide
                h[~same, n - 1] -= w[~same]
                h[~same, n] = w[~same]
    return h


@lru_cache(maxsize=64)
def _basis_cached(n_ctrl: int, s_key: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(N, N', N'') at s, as scipy.interpolate.BSpline evaluates them (tests/test_bspline.py:
    the same bits), in numpy only: importing the package does not import scipy.interpolate
    (0.7 s; issue 17)."""
    s = np.asarray(s_key, dtype=float)
    t = knots(n_ctrl)
    # The knot span t[ell] <= s < t[ell+1]; s = 1 belongs to the last one (scipy's rule).
    ell = np.clip(np.searchsorted(t, s, side="right") - 1, DEGREE, n_ctrl - 1)
    rows = np.arange(len(s))[:, None]
    out = []
    for nu in range(3):
        B = np.zeros((len(s), n_ctrl))
        B[rows, ell[:, None] - DEGREE + np.arange(DEGREE + 1)] = _de_boor(t, s, ell, nu) + 0.0  # no -0.0
        B.setflags(write=False)
        out.append(B)
    return tuple(out)


def basis(n_ctrl: int, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Basis matrices (N, N', N''), each (len(s), n_ctrl), at normalised times s in [0, 1].

    d/ds derivatives; divide by T and T^2 for time derivatives.
    """
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    return _basis_cached(n_ctrl, tuple(np.round(s, 15)))


def evaluate(ctrl: np.ndarray, duration: float, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q, qd, qdd, each (len(t), n_dof), of control points ctrl (n_ctrl, n_dof) at times t (s)."""
    N0, N1, N2 = basis(ctrl.shape[0], np.asarray(t) / duration)
    return N0 @ ctrl, N1 @ ctrl / duration, N2 @ ctrl / duration**2


def fit(values: np.ndarray, n_ctrl: int, s=None) -> np.ndarray:
    """Least-squares control points (n_ctrl, n_dof) of a profile sampled at s (default uniform)."""
    values = np.asarray(values, dtype=float)
    s = np.linspace(0.0, 1.0, values.shape[0]) if s is None else s
    N0 = basis(n_ctrl, s)[0]
    return np.linalg.lstsq(N0, values, rcond=None)[0]
