"""Clamped cubic B-splines (deliversim.motion.bspline): the properties the problems rely on.

Partition of unity and non-negative weights make a profile stay inside the convex hull of
its control points for all time, so bounds on the control points are joint limits for all
time (not only at the samples); derivatives are checked against finite differences.
"""

from __future__ import annotations

import numpy as np
import pytest

from deliversim.motion.bspline import DEGREE, basis, evaluate, fit, knots
from deliversim.tasks.lift import lift_problem, solve_lift
from deliversim.tasks.settings import LiftSettings

DENSE = np.linspace(0.0, 1.0, 4001)


def _away_from_knots(n_ctrl: int, s: np.ndarray, h: float) -> np.ndarray:
    """The s at least 2 h from every knot: a central difference there spans one polynomial piece."""
    inner = np.unique(knots(n_ctrl))
    return s[np.min(np.abs(s[:, None] - inner[None, :]), axis=1) > 2 * h]


@pytest.mark.parametrize("n_ctrl", [4, 5, 8, 12])
def test_partition_of_unity_and_nonnegative_weights(n_ctrl):
    N0, N1, N2 = basis(n_ctrl, DENSE)
    assert N0.shape == (len(DENSE), n_ctrl)
    np.testing.assert_allclose(N0.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(N1.sum(axis=1), 0.0, rtol=0, atol=1e-10)  # d/ds of 1
    np.testing.assert_allclose(N2.sum(axis=1), 0.0, rtol=0, atol=1e-8)
    assert N0.min() >= -1e-15
    # Clamped: the profile starts at the first control point and ends at the last one,
    # and its slope at each end is set by the two outermost control points only.
    np.testing.assert_allclose(N0[0], np.eye(n_ctrl)[0], atol=1e-15)
    np.testing.assert_allclose(N0[-1], np.eye(n_ctrl)[-1], atol=1e-15)
    assert np.count_nonzero(np.abs(N1[0]) > 1e-12) == 2
    assert np.count_nonzero(np.abs(N1[-1]) > 1e-12) == 2
    # Local support: each basis function is non-zero on at most DEGREE + 1 knot spans.
    span = 1.0 / (n_ctrl - DEGREE)
    for j in range(n_ctrl):
        support = DENSE[N0[:, j] > 1e-12]
        assert support[-1] - support[0] <= (DEGREE + 1) * span + 1e-9


@pytest.mark.parametrize("n_ctrl", [4, 8, 13, 23])
def test_basis_equals_scipys_bspline_bit_for_bit(n_ctrl):
    """The numpy de Boor recursion against scipy's BSpline, the reference it replaced:
    values and both derivatives, the same bits (the same operations in the same order), at
    and between the knots (an interior knot belongs to the span on its right)."""
    from scipy.interpolate import BSpline

    t = knots(n_ctrl)
    rng = np.random.default_rng(n_ctrl)
    s = np.round(np.concatenate([np.linspace(0.0, 1.0, 401), t, rng.random(200)]), 15)  # as basis() keys them
    for nu, mine in enumerate(basis(n_ctrl, s)):
        ref = np.nan_to_num(np.column_stack([
            BSpline(t, np.eye(n_ctrl)[j], DEGREE, extrapolate=False)(s, nu=nu) for j in range(n_ctrl)
        ]))
        np.testing.assert_array_equal(mine, ref)


def test_knot_vector_and_too_few_control_points():
    t = knots(8)
    assert len(t) == 8 + DEGREE + 1
    np.testing.assert_array_equal(t[:4], 0.0)
    np.testing.assert_array_equal(t[-4:], 1.0)
    np.testing.assert_allclose(np.diff(t[3:-3]), 0.2)  # uniform inner knots
    with pytest.raises(ValueError, match="at least 4 control points"):
        knots(3)


@pytest.mark.parametrize("n_ctrl", [4, 8])
def test_derivatives_equal_finite_differences(n_ctrl):
    rng = np.random.default_rng(n_ctrl)
    c = rng.normal(size=(n_ctrl, 3))
    h = 1e-3  # the truncation error is known exactly (below), so h need not be tiny
    s = _away_from_knots(n_ctrl, np.linspace(h, 1 - h, 997), h)
    N0p, N1p, N2p = basis(n_ctrl, s + h)
    N0m, N1m, N2m = basis(n_ctrl, s - h)
    _, N1, N2 = basis(n_ctrl, s)
    jerk = (N2p - N2m) @ c / (2 * h)  # the third derivative, constant on each piece
    roundoff = 100 * np.finfo(float).eps / h  # scipy's basis values carry a few eps each
    # On a cubic piece the central difference of q is q' + h^2 q''' / 6 exactly, that of
    # q' (a quadratic) is q'' exactly: what remains is round-off.
    d1 = (N0p - N0m) @ c / (2 * h) - N1 @ c
    d2 = (N1p - N1m) @ c / (2 * h) - N2 @ c
    assert np.abs(d1 - h**2 / 6 * jerk).max() <= roundoff * np.abs(N0p @ c).max()
    assert np.abs(d2).max() <= roundoff * np.abs(N1p @ c).max()


def test_evaluate_scales_derivatives_by_the_duration():
    rng = np.random.default_rng(3)
    c = rng.normal(size=(8, 2))
    T, h = 1.7, 1e-5
    t = _away_from_knots(8, np.linspace(h, 1 - h, 501), h / T) * T
    q, qd, qdd = evaluate(c, T, t)
    qp, qdp, _ = evaluate(c, T, t + h)
    qm, qdm, _ = evaluate(c, T, t - h)
    np.testing.assert_allclose((qp - qm) / (2 * h), qd, rtol=0, atol=1e-7)  # h^2 jerk / 6 ~ 1e-8
    np.testing.assert_allclose((qdp - qdm) / (2 * h), qdd, rtol=0, atol=1e-8)  # exact up to round-off
    # Second derivative continuous across the knots (C2), third derivative jumps.
    inner = knots(8)[4:-4] * T
    for tk in inner:
        a = evaluate(c, T, [tk - 1e-9, tk + 1e-9])[2]
        assert np.abs(a[1] - a[0]).max() < 1e-6


def test_fit_reproduces_a_spline_exactly():
    rng = np.random.default_rng(4)
    c = rng.normal(size=(8, 5))
    s = np.linspace(0, 1, 60)
    np.testing.assert_allclose(fit(basis(8, s)[0] @ c, 8, s), c, atol=1e-12)


def test_convex_hull_bounds_a_profile_for_all_time():
    """Control points inside [lo, hi] give a profile inside [lo, hi] everywhere, and a profile
    reaches a bound only where the control points of its span sit on it."""
    rng = np.random.default_rng(5)
    lo, hi = np.array([-1.0, 0.0, -2.5]), np.array([0.5, 1.6, 0.2])
    N0 = basis(8, DENSE)[0]
    for _ in range(50):
        c = rng.uniform(lo, hi, size=(8, 3))
        c[rng.integers(0, 8, 3), [0, 1, 2]] = hi  # some on the bounds
        q = N0 @ c
        assert np.all(q >= lo - 1e-14) and np.all(q <= hi + 1e-14)


def test_solved_lift_keeps_its_spline_joints_inside_the_limits_for_all_time(skeleton):
    """The joint limits are bounds on the control points (tasks.problem), so the spline DOFs
    of a solved lift are inside Table 2.3 on a dense grid, not only at the 26 samples."""
    skel, s = skeleton, LiftSettings()
    out = solve_lift(skel, s)
    pb = lift_problem(skel, s.numerics, False)
    ctrl = pb.layout.unpack(out.result.x)["C"]
    ind = list(pb.coords.independent)
    assert np.all(ctrl >= skel.q_lower[ind] - 1e-9)
    assert np.all(ctrl <= skel.q_upper[ind] + 1e-9)
    u = basis(ctrl.shape[0], DENSE)[0] @ ctrl
    assert np.all(u >= skel.q_lower[ind] - 1e-9)
    assert np.all(u <= skel.q_upper[ind] + 1e-9)
    # The sampled Motion is this spline at the samples.
    at_samples = basis(ctrl.shape[0], out.motion.time / out.result.duration)[0] @ ctrl
    np.testing.assert_allclose(out.motion.q[:, ind], at_samples, rtol=0, atol=1e-12)
