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


def _safe_div(a: np.ndarray, d: np.ndarray) -> np.ndarray:
    """a / d with 0 where d is 0 (the repeated knots of a clamped vector: 0/0 := 0)."""
    return np.divide(a, d, out=np.zeros_like(a), where=d > 0)


def _raise_degree(t: np.ndarray, s: np.ndarray, M: np.ndarray, k: int) -> np.ndarray:
    """Cox-de Boor: the degree-k basis (len(s), len(t)-k-1) from the degree-(k-1) one M."""
    i = np.arange(len(t) - k - 1)
    left = _safe_div(s[:, None] - t[i], t[i + k] - t[i]) * M[:, :-1]
    right = _safe_div(t[i + k + 1] - s[:, None], t[i + k + 1] - t[i + 1]) * M[:, 1:]
    return left + right


def _differentiate(t: np.ndarray, M: np.ndarray, k: int) -> np.ndarray:
    """d/ds of degree-k functions from the same derivative order of degree k-1, M:
    N'_{i,k} = k (N_{i,k-1} / (t_{i+k} - t_i) - N_{i+1,k-1} / (t_{i+k+1} - t_{i+1}))."""
    i = np.arange(len(t) - k - 1)
    return k * (_safe_div(M[:, :-1], t[i + k] - t[i]) - _safe_div(M[:, 1:], t[i + k + 1] - t[i + 1]))


@lru_cache(maxsize=64)
def _basis_cached(n_ctrl: int, s_key: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(N, N', N'') at s by the Cox-de Boor recursion (tests/test_bspline.py: equal to
    scipy's BSpline to round-off); numpy only, so that importing the package does not
    import scipy.interpolate (0.7 s; issue 17)."""
    s = np.asarray(s_key, dtype=float)
    t = knots(n_ctrl)
    # Degree 0: the indicator of each knot span [t_i, t_i+1); s = 1 belongs to the last one.
    span = np.clip(np.searchsorted(t, s, side="right") - 1, DEGREE, n_ctrl - 1)
    by_degree = [(span[:, None] == np.arange(len(t) - 1)).astype(float)]
    for k in range(1, DEGREE + 1):
        by_degree.append(_raise_degree(t, s, by_degree[-1], k))
    out = []
    for nu in range(3):
        M = by_degree[DEGREE - nu]
        for k in range(DEGREE - nu + 1, DEGREE + 1):
            M = _differentiate(t, M, k)
        M.setflags(write=False)
        out.append(M)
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
