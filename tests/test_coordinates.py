"""The planted-leg coordinate map (deliversim.tasks.coordinates): the legs of flat feet
follow the pelvis by two-link inverse kinematics, so the feet stay planted for all time,
not only at the samples; qd and qdd of the dependent legs come from CasADi's AD."""

from __future__ import annotations

import numpy as np
import pytest

from deliversim.dynamics.functions import dynamics_functions
from deliversim.dynamics.numeric import point_kinematics
from deliversim.model.skeleton import N_DOF
from deliversim.motion.bspline import evaluate, knots
from deliversim.tasks.coordinates import (
    MAX_LEG_EXTENSION,
    derivative_map,
    free_map,
    planted_map,
    project,
)
from deliversim.tasks.lift import lift_problem, solve_lift
from deliversim.tasks.settings import LiftSettings

LEGS = {"r": [6, 7, 8, 9], "l": [10, 11, 12, 13]}
FOOT_POINTS = ("heel", "ball", "toe")


@pytest.fixture(scope="module")
def skel(skeleton):
    return skeleton  # the session's: the lift NLP is cached per Skeleton instance


def _floor_positions(skel, ankle_y: float) -> dict[str, np.ndarray]:
    """Where a flat foot with its ankle at (ankle_y, 0) has its heel, ball and toe tip (m)."""
    pts = point_kinematics(skel, np.zeros(N_DOF))[0][0]
    names = dynamics_functions(skel).point_names
    ankle = pts[names.index("ankle_r")]
    return {n: pts[names.index(f"{n}_r")] - ankle + [ankle_y, 0.0] for n in FOOT_POINTS}


def _complete(cmap, u: np.ndarray, ankle_y) -> tuple[np.ndarray, np.ndarray]:
    """q (M, 14) and extension (M, 2) of independent coordinates u (M, n_ind)."""
    f = cmap.function.map(len(u))
    q, ext = f(u.T, np.tile(np.asarray(ankle_y, float)[:, None], (1, len(u))))
    return np.asarray(q).T, np.asarray(ext).T


def _random_pelvis_poses(rng, n: int) -> np.ndarray:
    """(n, 6) independent coordinates of planted_map: pelvis y, z offset, rotation, spine,
    shoulder, elbow; the pelvis low enough for a knee bent by more than ~5 deg."""
    u = np.empty((n, 6))
    u[:, 0] = rng.uniform(-0.15, 0.15, n)  # global_y (m)
    u[:, 1] = rng.uniform(-0.35, -0.03, n)  # global_z offset from standing height (m)
    u[:, 2] = rng.uniform(-0.3, 0.3, n)  # pelvis rotation (rad)
    u[:, 3] = rng.uniform(0.0, 1.5, n)
    u[:, 4] = rng.uniform(-2.0, 1.0, n)
    u[:, 5] = rng.uniform(-2.0, 0.0, n)
    return u


def test_map_layout(skel):
    both = planted_map(skel, ("r", "l"))
    assert both.independent == (0, 1, 2, 3, 4, 5)
    assert both.names == ("global_y", "global_z", "global_rot", "spine", "shoulder", "elbow")
    assert both.dependent == tuple(LEGS["r"] + LEGS["l"]) and both.planted == ("r", "l")
    np.testing.assert_array_equal(both.lower, skel.q_lower[:6])
    np.testing.assert_array_equal(both.upper, skel.q_upper[:6])
    right = planted_map(skel, ("r",))
    assert right.independent == (0, 1, 2, 3, 4, 5, 10, 11, 12, 13)
    q = np.arange(14.0)
    np.testing.assert_array_equal(project(right, q), q[list(right.independent)])
    free = free_map(skel)
    assert free.independent == tuple(range(14)) and free.planted == ()
    u = np.random.default_rng(0).normal(size=(5, 14))
    q_free, ext = _complete(free, u, [0.3, -0.2])
    np.testing.assert_array_equal(q_free, u)
    np.testing.assert_array_equal(ext, 0.0)


@pytest.mark.parametrize("ankle_y", [0.0, 0.37])
def test_planted_feet_are_flat_at_their_floor_positions(skel, ankle_y):
    cmap = planted_map(skel, ("r", "l"))
    u = _random_pelvis_poses(np.random.default_rng(1), 400)
    u[:, 0] += ankle_y
    q, ext = _complete(cmap, u, [ankle_y, ankle_y])
    np.testing.assert_array_equal(q[:, :6], u)
    pos = point_kinematics(skel, q)[0]
    names = dynamics_functions(skel).point_names
    target = _floor_positions(skel, ankle_y)
    for s in ("r", "l"):
        for n in FOOT_POINTS:
            np.testing.assert_allclose(pos[:, names.index(f"{n}_{s}")], np.tile(target[n], (len(u), 1)), rtol=0,
                                       atol=1e-12, err_msg=f"{n}_{s}")
        hip, knee, ankle, mtp = (q[:, i] for i in LEGS[s])
        np.testing.assert_array_equal(mtp, 0.0)  # toes flat
        assert np.all(knee > 0.0)  # the knee bends forward, never backward
        # The extension ratio is the hip-ankle distance over the leg length.
        d = np.hypot(pos[:, names.index("pelvis"), 0] - ankle_y, pos[:, names.index("pelvis"), 1])
        L = skel.lengths["thigh"] + skel.lengths["shank"]
        np.testing.assert_allclose(ext[:, "rl".index(s)], d / L, rtol=1e-12)
    # Both legs of one pelvis pose with the same ankle point are the same leg.
    np.testing.assert_array_equal(q[:, LEGS["r"]], q[:, LEGS["l"]])


def _fd4(f, t: np.ndarray, h: float) -> np.ndarray:
    """Fourth-order central difference of f at t (error h^4 f^(5) / 30)."""
    return (-f(t + 2 * h) + 8 * f(t + h) - 8 * f(t - h) + f(t - 2 * h)) / (12 * h)


def test_dependent_velocities_and_accelerations_equal_finite_differences(skel):
    """qd = J ud and qdd = J udd + (dJ/dt) ud of the legs, along a smooth pelvis path."""
    cmap = planted_map(skel, ("r", "l"))
    dm = derivative_map(cmap)
    rng = np.random.default_rng(2)
    base = _random_pelvis_poses(rng, 1)[0]
    amp = rng.uniform(-0.1, 0.1, 6)
    w = rng.uniform(2.0, 6.0, 6)
    ankle_y = np.zeros(2)

    def path(t):  # u(t), ud(t), udd(t), each (M, 6)
        t = np.asarray(t)[:, None]
        return base + amp * np.sin(w * t), amp * w * np.cos(w * t), -amp * w**2 * np.sin(w * t)

    def q_of(t):
        return np.asarray(dm.map(len(t))(*(v.T for v in path(t)), np.tile(ankle_y[:, None], (1, len(t))))[0]).T

    def qd_of(t):
        return np.asarray(dm.map(len(t))(*(v.T for v in path(t)), np.tile(ankle_y[:, None], (1, len(t))))[1]).T

    t = np.linspace(0.0, 1.0, 201)
    out = dm.map(len(t))(*(v.T for v in path(t)), np.tile(ankle_y[:, None], (1, len(t))))
    qd, qdd = (np.asarray(v).T for v in out[1:3])
    h = 1e-3
    dep = LEGS["r"] + LEGS["l"]
    np.testing.assert_allclose(_fd4(q_of, t, h)[:, dep], qd[:, dep], rtol=0, atol=1e-8)
    np.testing.assert_allclose(_fd4(qd_of, t, h)[:, dep], qdd[:, dep], rtol=0, atol=1e-7)
    assert np.abs(qd[:, dep]).max() > 0.1 and np.abs(qdd[:, dep]).max() > 1.0  # not trivially zero


@pytest.fixture(scope="module")
def solved_baseline(skel):
    """(outcome, control points (n_ctrl, 6), coordinate map) of the baseline lift."""
    s = LiftSettings()
    out = solve_lift(skel, s)
    pb = lift_problem(skel, s.numerics, False)
    return out, pb.layout.unpack(out.result.x)["C"], pb.coords


def _dense(ctrl, cmap, T: float, t: np.ndarray):
    u, ud, udd = evaluate(ctrl, T, t)
    out = derivative_map(cmap).map(len(t))(u.T, ud.T, udd.T, np.zeros((2, len(t))))
    return tuple(np.asarray(v).T for v in out)  # q, qd, qdd (M, 14), extension (M, 2)


def test_solved_lift_keeps_the_feet_planted_between_samples_too(skel, solved_baseline):
    """Heel, ball and toe of both feet stay at their floor positions within 1e-9 m on a grid
    about 80 times denser than the 26 samples the constraints hold at."""
    out, ctrl, cmap = solved_baseline
    T = out.result.duration
    t = np.linspace(0.0, T, 1921)
    q, _, _, ext = _dense(ctrl, cmap, T, t)
    pos = point_kinematics(skel, q)[0]
    names = dynamics_functions(skel).point_names
    target = _floor_positions(skel, 0.0)
    for s in ("r", "l"):
        for n in FOOT_POINTS:
            err = np.abs(pos[:, names.index(f"{n}_{s}")] - target[n]).max()
            assert err < 1e-9, f"{n}_{s} moves {err:.2e} m"
    # The leg-extension bound holds at the samples; between them the knee may straighten a
    # hair further (a bound, not a singularity), but it stays clear of the straight knee
    # where the map's acos would clip and the foot would lift.
    ext_samples = _dense(ctrl, cmap, T, out.motion.time)[3]
    assert ext_samples.max() <= MAX_LEG_EXTENSION + 1e-9
    assert ext.max() < 1.0 - 1e-4
    # Dependent leg angles inside Table 2.3 on the dense grid as well.
    dep = LEGS["r"] + LEGS["l"]
    assert np.all(q[:, dep] >= skel.q_lower[dep] - 1e-9)
    assert np.all(q[:, dep] <= skel.q_upper[dep] + 1e-9)


def test_solved_lift_leg_rates_equal_finite_differences(solved_baseline):
    out, ctrl, cmap = solved_baseline
    T = out.result.duration
    h = 2e-4
    # Times at least 2 h (the stencil's reach) from the spline knots, where qdd has kinks.
    kn = np.unique(knots(ctrl.shape[0])) * T
    t = np.linspace(2 * h, T - 2 * h, 400)
    t = t[np.min(np.abs(t[:, None] - kn[None, :]), axis=1) > 3 * h]
    q, qd, qdd, _ = _dense(ctrl, cmap, T, t)

    def q_of(x):
        return _dense(ctrl, cmap, T, x)[0]

    def qd_of(x):
        return _dense(ctrl, cmap, T, x)[1]

    dep = LEGS["r"] + LEGS["l"]
    scale_qd, scale_qdd = np.abs(qd[:, dep]).max(), np.abs(qdd[:, dep]).max()
    assert scale_qd > 0.5 and scale_qdd > 5.0  # the legs really move
    np.testing.assert_allclose(_fd4(q_of, t, h)[:, dep], qd[:, dep], rtol=0, atol=1e-8 * scale_qd)
    np.testing.assert_allclose(_fd4(qd_of, t, h)[:, dep], qdd[:, dep], rtol=0, atol=1e-6 * scale_qdd)
    # At the samples the dense evaluation is the solved Motion.
    qs, qds, qdds, _ = _dense(ctrl, cmap, T, out.motion.time)
    for a, b in ((qs, out.motion.q), (qds, out.motion.qd), (qdds, out.motion.qdd)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-10)
