"""The effort against the force-velocity strength (deliversim.dynamics.strength,
Numerics.force_velocity)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from deliversim.dynamics.strength import F_FLOOR, OMEGA_MAX, velocity_factor


def test_the_force_velocity_curve_of_de_groote_2016():
    """Isometric 1; concentric (torque and motion the same way) weaker, to the floor at the
    highest shortening speed; eccentric stronger, towards 1.8; monotonic in the speed."""
    assert velocity_factor(np.array(0.0), np.array(30.0)) == pytest.approx(1.0, abs=3e-3)
    w = np.linspace(-OMEGA_MAX, OMEGA_MAX, 81)
    f = velocity_factor(w, np.full_like(w, 30.0))  # positive torque: positive speed is concentric
    assert np.all(np.diff(f) < 0)
    assert f[-1] == pytest.approx(F_FLOOR, abs=0.01) and 1.7 < f[0] < 1.8
    # The same speed against a negative torque is eccentric: the curve mirrored.
    np.testing.assert_allclose(velocity_factor(w, np.full_like(w, -30.0)), f[::-1], rtol=1e-9)
    assert velocity_factor(np.array(OMEGA_MAX / 2), np.array(30.0)) < 0.35  # Hill: steep


def test_casadi_and_numpy_agree():
    w, t = np.array([[-7.0, 0.5, 11.0]]), np.array([[3.0, -0.2, 40.0]])
    W, T = ca.SX.sym("w", 1, 3), ca.SX.sym("t", 1, 3)
    fn = ca.Function("f", [W, T], [velocity_factor(W, T, xp=ca)])
    np.testing.assert_allclose(np.array(fn(w, t)), velocity_factor(w, t), rtol=1e-12)


def test_a_lift_with_force_velocity_strength_costs_the_active_torque_at_its_speed(skeleton):
    """The solved lift's effort is the integral of (tau / (range f(v)))^2 recomputed from its
    own q, qd and tau, and the speed makes the same motion cost more than isometrically."""
    from deliversim.model.skeleton import ACTUATED_DOFS
    from deliversim.tasks.lift import solve_lift
    from deliversim.tasks.settings import LiftSettings, Numerics

    thesis = solve_lift(skeleton, LiftSettings())
    fv = solve_lift(skeleton, LiftSettings(numerics=Numerics(force_velocity=True)))
    r = fv.result
    assert r.success and r.max_violation <= 1e-6
    act = list(ACTUATED_DOFS)
    rng = skeleton.tau_upper[act] - skeleton.tau_lower[act]
    tau = r.tau[:, act]
    t = np.linspace(0.0, r.duration, r.q.shape[0])
    cost = ((tau / rng / velocity_factor(r.qd[:, act], tau)) ** 2).sum(axis=1)
    assert np.trapezoid(cost, t) == pytest.approx(r.effort, rel=1e-9)
    assert r.effort > thesis.result.effort
    assert np.trapezoid(((tau / rng) ** 2).sum(axis=1), t) < r.effort  # the speed's price
