"""Two-joint muscles in the effort (Numerics.biarticular, deliversim.dynamics.biarticular)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from deliversim.dynamics.biarticular import MUSCLES, N_MUSCLES, first_joints, moment_matrix, upper_bounds
from deliversim.model.skeleton import ACTUATED_DOFS, DOF_NAMES


def test_each_muscle_pulls_its_two_joints_the_anatomical_way():
    """Gastrocnemius: plantarflexes (+ankle) and flexes the knee (+); rectus femoris: extends
    the knee (-) and flexes the hip (-); hamstrings: extend the hip (+) and flex the knee (+);
    each column acts on its own leg's two joints only, at ratio x its first joint's moment."""
    R = moment_matrix()
    assert R.shape == (N_MUSCLES, len(DOF_NAMES))
    expected = {"gastrocnemius": {"ankle": 1, "knee": 1}, "rectus_femoris": {"knee": -1, "hip": -1},
                "hamstrings": {"hip": 1, "knee": 1}}
    for k, (side, m) in enumerate((s, m) for s in ("r", "l") for m in MUSCLES):
        row = {DOF_NAMES[j]: v for j, v in enumerate(R[k]) if v}
        assert set(row) == {f"{m.first}_{side}", f"{m.second}_{side}"}
        for joint, sign in expected[m.name].items():
            assert np.sign(row[f"{joint}_{side}"]) == sign
        assert abs(row[f"{m.first}_{side}"]) == 1.0 and abs(row[f"{m.second}_{side}"]) == m.ratio


def test_a_lift_with_two_joint_muscles_splits_each_sample_optimally(skeleton):
    """With Numerics.biarticular a lift still converges; its effort is the integral of the
    mono-articular remainders' and the muscles' squared shares; every sample's muscle moments
    are the bounded least-squares split of that sample's active torques (scipy, independent
    of IPOPT); and the effort is below the joint-torque effort's."""
    from deliversim.dynamics.passive import passive_torques
    from deliversim.tasks.lift import solve_lift
    from deliversim.tasks.settings import LiftSettings, Numerics

    joint_only = solve_lift(skeleton, LiftSettings(numerics=Numerics(passive_moments=True)))
    o = solve_lift(skeleton, LiftSettings(numerics=Numerics(passive_moments=True, biarticular=True)))
    r = o.result
    assert r.success and r.max_violation <= 1e-6
    act = list(ACTUATED_DOFS)
    rng = skeleton.tau_upper - skeleton.tau_lower
    first = first_joints()
    share = o.problem.layout.unpack(r.x)["A"]  # (S, N_MUSCLES), over the first joint's range
    u = share * rng[first]  # N m at the first joint
    bound = upper_bounds(skeleton.tau_lower, skeleton.tau_upper)
    assert np.all(u >= -1e-9) and np.all(u <= bound + 1e-9)
    assert u.max() > 1.0  # the muscles do take part
    active = r.tau - passive_torques(r.q)
    R = moment_matrix()
    mono = (active - u @ R)[:, act] / rng[act]
    t = np.linspace(0.0, r.duration, r.q.shape[0])
    assert np.trapezoid((mono**2).sum(axis=1) + (share**2).sum(axis=1), t) == pytest.approx(r.effort, rel=1e-9)
    # Per sample: min ||(active - R^T u) / rng||^2 + ||u / rng_first||^2 over 0 <= u <= bound.
    A_ls = np.vstack([(R.T[act] * rng[first]) / rng[act][:, None], np.eye(N_MUSCLES)])
    for k in range(r.q.shape[0]):
        b = np.concatenate([active[k, act] / rng[act], np.zeros(N_MUSCLES)])
        best = lsq_linear(A_ls, b, bounds=(0.0, bound / rng[first]), tol=1e-12).x
        np.testing.assert_allclose(share[k], best, atol=2e-4)
    assert r.effort < joint_only.result.effort
