"""The automatic guess of the walking phases and the balance continuation of a cold start
(issue 17, item 3: cold solves fast enough that the seeds are a convenience)."""

from __future__ import annotations

import numpy as np
import pytest

from deliversim.motion.bspline import basis
from deliversim.tasks.carry import solve_carry
from deliversim.tasks.coordinates import MAX_LEG_EXTENSION
from deliversim.tasks.deliver import DeliverySettings, start_guess, start_params
from deliversim.tasks.lift import initial_guess, solve_lift
from deliversim.tasks.posture import reach_posture
from deliversim.tasks.refine import ROOT_RESIDUAL_STEPS, coarse_numerics, through_balance
from deliversim.tasks.settings import LiftSettings
from deliversim.tasks.transition import transition_numerics, transition_problem
from deliversim.tasks.walking_guess import GUESS_MAX_EXTENSION


@pytest.fixture(scope="module")
def start_case(skeleton):
    """The default delivery's start transition (coarse problem) and its parameters."""
    settings = DeliverySettings.for_model("thesis")
    lift = solve_lift(skeleton, settings.lift(), phase="lift")
    carry = solve_carry(skeleton, settings.carry())
    pb = transition_problem(skeleton, coarse_numerics(transition_numerics("start")), "start")
    return pb, start_params(skeleton, settings, lift, carry)


def test_start_guess_begins_and_ends_in_the_states_the_transition_must_join(skeleton, start_case):
    """At rest after the lift, in the carrying step's state (velocities per second) at the
    end: the guess's splines meet both, so IPOPT starts on the boundary conditions."""
    pb, params = start_case
    x = start_guess(skeleton, pb, params)
    v = pb.layout.unpack(x)
    N0, N1, _ = basis(pb.layout.n_ctrl, [0.0, 1.0])
    u, du = N0 @ v["C"], N1 @ v["C"] / v["T"]
    np.testing.assert_allclose(u[0], params["u0"], atol=1e-12)
    np.testing.assert_allclose(du[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(du[1], params["du1"], atol=1e-12)
    # The end is the carrying step's first state moved by the guessed first step.
    moved = np.asarray(params["u1"]) - u[1]
    assert np.ptp(moved[[0, 6, 10]]) < 1e-12 and np.abs(np.delete(moved, [0, 6, 10])).max() < 1e-12
    g, _ = (np.asarray(a).ravel() for a in pb.g_fn(x, pb.pack_params(params)))
    rows = np.isin(pb.g_names, ["start_state_q", "start_state_qd", "end_state_q", "end_state_qd"])
    assert rows.sum() > 0 and np.abs(g[rows] - pb.lbg[rows]).max() < 1e-9


def test_start_guess_keeps_every_leg_within_reach(skeleton, start_case):
    """The blended pelvis used to carry a leg past its length at a few samples, where the leg
    map clips (knee accelerations of 1400-4000 rad/s^2 in the guess)."""
    pb, params = start_case
    v = pb.layout.unpack(start_guess(skeleton, pb, params))
    s = np.linspace(0.0, 1.0, 401)
    u = basis(pb.layout.n_ctrl, s)[0] @ v["C"]
    ext = np.asarray(pb.coords.function.map(len(s))(u.T, np.zeros((2, len(s))))[1])
    assert ext.max() <= MAX_LEG_EXTENSION  # nowhere clipped (the ends are standing, legs at 0.999)
    inner = (s > 0.1) & (s < 0.9)
    assert ext[:, inner].max() <= GUESS_MAX_EXTENSION + 0.01  # the spline fit rounds the drop's corners


def test_balance_continuation_reaches_the_exact_problem_and_its_optimum(skeleton):
    """Through the relaxed root residual the lift ends at an optimum of the exact problem:
    feasible on its bounds (judged against them), a KKT point (a warm restart stays put), as
    low as the direct solve's (here lower: 0.06971 against 0.06987, another local optimum);
    the iterations of every step are counted, and a relaxed step holds its own band only."""
    settings = LiftSettings()
    seeded = solve_lift(skeleton, settings)
    pb, params = seeded.problem, seeded.params
    box_mass = settings.weight / skeleton.gravity
    q0, q1 = (reach_posture(skeleton, d, h, box_mass)[0]
              for d, h in ((settings.d1, settings.h1), (settings.d2, settings.h2)))
    x0 = initial_guess(pb, skeleton, q0, q1, box_mass)
    direct = pb.solve(params, x0)
    relaxed = through_balance(pb, params, x0)
    assert direct.success and relaxed.success and relaxed.max_violation <= 1e-6
    assert relaxed.objective <= direct.objective * (1 + 1e-6)
    again = pb.solve(params, relaxed.x, lam=(relaxed.lam_x, relaxed.lam_g))
    assert again.success and again.iterations <= 3
    assert again.objective == pytest.approx(relaxed.objective, rel=1e-8)
    r = ROOT_RESIDUAL_STEPS[0]
    root = np.array(pb.g_names) == "root_residual"
    lbg, ubg = pb.lbg.copy(), pb.ubg.copy()
    lbg[root], ubg[root] = -r, r
    first = pb.solve(params, x0, lbg=lbg, ubg=ubg)
    assert first.success and relaxed.iterations > first.iterations
    g, _ = (np.asarray(a).ravel() for a in pb.g_fn(first.x, pb.pack_params(params)))
    assert np.abs(g[root]).max() <= r + 1e-8  # within its band
    assert np.abs(g[root]).max() > 1e-3  # and using it: the relaxed problem is another one
