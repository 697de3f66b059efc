"""Passive elastic joint moments (Riener & Edrich 1999; deliversim.dynamics.passive)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from deliversim.dynamics.passive import leg_moments, passive_torques
from deliversim.model.skeleton import DOF_NAMES

D = np.radians


def test_the_published_equations_at_the_neutral_posture():
    hip, knee, ankle = leg_moments(0.0, 0.0, 0.0)
    assert hip == -(np.exp(1.4655) - np.exp(1.3403) + 8.072)  # a flexion moment: negative q_hip
    assert knee == np.exp(1.800) - np.exp(-3.971) - 4.820 + np.exp(2.220)
    assert ankle == np.exp(2.1016) - np.exp(-7.9763) - 1.792


def test_the_moments_resist_the_end_of_range():
    # A straight knee is pushed into flexion (capsule and ligaments), a deeply flexed one back.
    assert leg_moments(0.0, 0.0, 0.0)[1] > 5.0 and leg_moments(0.0, D(110), 0.0)[1] < -5.0
    # Dorsiflexion (negative q_ankle) stretches the calf: a plantarflexion moment (positive).
    assert leg_moments(0.0, 0.0, D(-20))[2] > 30.0
    # A hip extended 20 deg (positive q_hip) is pulled forward: a flexion moment (negative).
    assert leg_moments(D(20), 0.0, 0.0)[0] < -15.0


def test_the_gastrocnemius_couples_knee_and_ankle():
    """The calf muscles cross the knee: a straight knee stretches them more."""
    straight = leg_moments(0.0, 0.0, D(-15))[2]
    bent = leg_moments(0.0, D(60), D(-15))[2]
    assert straight > bent + 10.0


def test_casadi_and_numpy_agree_and_only_the_legs_get_moments():
    rng = np.random.default_rng(3)
    q = rng.uniform(-0.6, 0.6, size=(7, 14))
    q[:, [7, 11]] = rng.uniform(0.0, 1.5, size=(7, 2))  # knees flex
    ref = passive_torques(q)
    sx = ca.SX.sym("q", 7, 14)
    got = np.asarray(ca.Function("p", [sx], [passive_torques(sx, xp=ca)])(q))
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)
    legs = [DOF_NAMES.index(f"{j}_{s}") for s in "rl" for j in ("hip", "knee", "ankle")]
    others = [i for i in range(14) if i not in legs]
    assert np.all(ref[:, others] == 0.0) and np.all(ref[:, legs] != 0.0)


def test_a_lift_with_passive_moments_costs_and_bounds_only_the_active_moment(skeleton):
    """Numerics.passive_moments: the effort is the integral of ((net - passive) / range)^2
    and the strength limits hold on net - passive; the net moment stays the inverse dynamics."""
    from deliversim.model.skeleton import ACTUATED_DOFS
    from deliversim.tasks.lift import solve_lift
    from deliversim.tasks.settings import LiftSettings, Numerics

    thesis = solve_lift(skeleton, LiftSettings())
    passive = solve_lift(skeleton, LiftSettings(numerics=Numerics(passive_moments=True)))
    r = passive.result
    assert r.success and r.max_violation <= 1e-6
    act = list(ACTUATED_DOFS)
    rng = skeleton.tau_upper[act] - skeleton.tau_lower[act]
    active = (r.tau - passive_torques(r.q))[:, act]
    t = np.linspace(0.0, r.duration, r.q.shape[0])
    assert np.trapezoid(((active / rng) ** 2).sum(axis=1), t) == pytest.approx(r.effort, rel=1e-9)
    assert np.all(active >= skeleton.tau_lower[act] - 1e-6) and np.all(active <= skeleton.tau_upper[act] + 1e-6)
    # The tissues carry part of the load for free: less active effort than the thesis's model.
    assert r.effort < thesis.result.effort
