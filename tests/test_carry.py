"""Carrying step (thesis chapter 5): convergence, symmetry, contact schedule, trends."""

from __future__ import annotations

import numpy as np
import pytest

from deliversim.dynamics.functions import CONTACT_KEYS, dynamics_functions
from deliversim.motion.bspline import evaluate
from deliversim.motion.shift import MIRROR
from deliversim.tasks.carry import (
    HEEL_OFF,
    THESIS_LEG_LENGTH,
    TOE_OFF,
    CarrySettings,
    carry_problem,
    default_step_length,
    mirrored_steps,
    solve_carry,
)
from deliversim.tasks.coordinates import derivative_map


@pytest.fixture(scope="module")
def baseline(skeleton):
    """Solved from a neighbouring seed, not its own (tests/test_seeds.py: same optimum as cold)."""
    return solve_carry(skeleton, CarrySettings.for_model("thesis"), exclude_seeds=("carry__80N_1.2",))


def _dense(skel, outcome, n=401):
    """q, qd, qdd on a dense grid from the solved splines (between the samples too)."""
    pb = carry_problem(skel, CarrySettings.for_model("thesis").numerics)
    C = pb.layout.unpack(outcome.result.x)["C"]
    T = outcome.result.duration
    t = np.linspace(0.0, T, n)
    u, ud, udd = evaluate(C, T, t)
    q, qd, qdd, _ = (np.asarray(v).T for v in derivative_map(pb.coords).map(n)(u.T, ud.T, udd.T, np.zeros(2)))
    return t, q, qd, qdd


def test_baseline_converges_within_tolerance(baseline):
    r = baseline.result
    assert r.success, r.status
    assert r.max_violation <= 1e-6
    assert np.abs(r.tau[:, :3]).max() < 1e-6 * 1000  # root residual (N, N m) at every sample


def test_symmetry_legs_swap_and_body_advances_one_step(baseline):
    m = baseline.motion
    L = baseline.extra["step_length_m"]
    q0, q1 = m.q[0], m.q[-1]
    expected = q0[MIRROR].copy()
    expected[0] += L
    np.testing.assert_allclose(q1, expected, atol=1e-6)
    np.testing.assert_allclose(m.qd[-1], m.qd[0][MIRROR], atol=1e-6)
    # Average speed is the requested one.
    assert (q1[0] - q0[0]) / m.duration == pytest.approx(1.2, rel=1e-9)


def test_single_support_stance_foot_carries_everything(baseline, skeleton):
    m = baseline.motion
    s = m.time / m.duration
    swing = (s > TOE_OFF + 1e-9) & (s < 1 - 1e-9)
    grf = m.grf()
    assert np.abs(grf["l"][swing]).max() == 0.0  # left in the air: no force at all
    # Newton at every sample: the feet's force equals total mass x (CoM acceleration + g).
    from deliversim.dynamics.numeric import point_kinematics

    fns = dynamics_functions(skeleton)
    acc = point_kinematics(skeleton, m.q, m.qd, m.qdd, m.box_mass[0])[2][:, fns.point_index("com_with_box")]
    mass = skeleton.total_mass + m.box_mass[0]
    fz = grf["r"][:, 1] + grf["l"][:, 1]
    fy = grf["r"][:, 0] + grf["l"][:, 0]
    np.testing.assert_allclose(fz, mass * (acc[:, 1] + skeleton.gravity), atol=1e-5)
    np.testing.assert_allclose(fy, mass * acc[:, 0], atol=1e-5)
    assert (grf["r"][swing, 1] > 0).all()


def test_vertical_momentum_repeats_over_the_step(baseline, skeleton):
    """Over a periodic step the CoM's vertical velocity returns (so the vertical force
    averages to the weight in continuous time), checked on the dense spline motion."""
    from deliversim.dynamics.numeric import point_kinematics

    t, q, qd, qdd = _dense(skeleton, baseline)
    k = dynamics_functions(skeleton).point_index("com_with_box")
    _, vel, acc = point_kinematics(skeleton, q, qd, qdd, baseline.motion.box_mass[0])
    assert vel[-1, k, 1] == pytest.approx(vel[0, k, 1], abs=1e-6)
    assert abs(np.trapezoid(acc[:, k, 1], t)) < 1e-3  # m/s, dense quadrature of a smooth spline motion


def test_contacts_are_unilateral_inside_friction_and_cop_in_foot(baseline, skeleton):
    m = baseline.motion
    f = m.f_contact
    assert (f[:, 1::2] >= -1e-6).all()
    assert (np.abs(f[:, 0::2]) <= skeleton.friction * f[:, 1::2] + 1e-6).all()
    pts = m.points()
    cop = m.cop()
    for side in ("r", "l"):
        on = ~np.isnan(cop[side])
        assert (cop[side][on] >= pts[f"heel_{side}"][on, 0] - 1e-6).all()
        assert (cop[side][on] <= pts[f"toe_{side}"][on, 0] + 1e-6).all()


def test_feet_stay_put_and_swing_foot_clears_floor_between_samples(baseline, skeleton):
    """On a dense grid (not just the samples): the stance ball does not slide or sink, the
    swing foot never touches the floor before touch-down."""
    t, q, qd, qdd = _dense(skeleton, baseline)
    fns = dynamics_functions(skeleton)
    from deliversim.dynamics.numeric import point_kinematics

    pos = point_kinematics(skeleton, q)[0]
    s = t / t[-1]
    ball_r = pos[:, fns.point_index("ball_r")]
    np.testing.assert_allclose(ball_r, np.zeros_like(ball_r), atol=1e-9)  # right ball fixed all step
    flat = s <= HEEL_OFF
    for n in ("heel_r", "toe_r"):
        assert np.abs(pos[flat, fns.point_index(n), 1]).max() < 1e-9
    swing = (s > TOE_OFF + 0.02) & (s < 0.98)
    for n in ("heel_l", "ball_l", "toe_l"):
        assert pos[swing, fns.point_index(n), 1].min() > 0.0, n


def test_gait_is_not_a_shuffle_nor_high_stepping(baseline):
    """Against normal walking (e.g. Winter 1991: swing-knee flexion ~60-65 deg, stance knee
    ~15-20 deg, hip range ~40-45 deg): the swing knee flexes well (a shuffle stays below
    ~20 deg) without high-stepping (effort alone, without the discomfort term, swings it to
    87 deg). With the dynamically similar step the hip range (~58 deg) and the stance knee
    (~34-42 deg) stay well below the 73 and 51 deg of the longer adult step; the stance knee
    still flexes too much (a known limit: docs/findings/carrying.md)."""
    m = baseline.motion
    deg = np.degrees(m.q)
    s = m.time / m.duration
    swing = s > TOE_OFF
    knee_l, knee_r = deg[:, 11], deg[:, 7]
    assert 40.0 < knee_l[swing].max() < 70.0
    assert 5.0 < knee_r[s <= 0.5].max() < 48.0
    hip = np.concatenate([deg[:, 6], deg[:, 10]])
    assert 25.0 < hip.max() - hip.min() < 65.0


def test_default_step_is_dynamically_similar_for_the_model_legs(skeleton):
    """The default step length scales with the legs (Alexander 1984): the model's legs are
    thigh + shank of the skeleton; for 0.92 m adult legs it gives normal walking's ~0.6 m at
    1.2 m/s, and over the walking speeds the default is a valid step (cadence in range)."""
    assert pytest.approx(skeleton.lengths["thigh"] + skeleton.lengths["shank"], abs=1e-12) == THESIS_LEG_LENGTH
    assert 0.58 < default_step_length(1.2, 0.92) < 0.66
    assert default_step_length(1.2) == pytest.approx(0.54, abs=0.01)
    # Dynamic similarity: the same Froude number gives the same step in leg lengths.
    v_model = 1.2 * np.sqrt(THESIS_LEG_LENGTH / 0.92)
    assert default_step_length(v_model) / THESIS_LEG_LENGTH == pytest.approx(default_step_length(1.2, 0.92) / 0.92)
    for speed in (0.31, 0.7, 1.0, 1.4, 2.0):
        CarrySettings.for_model("thesis", speed=speed).validate()


def test_pelvis_and_trunk_sway_as_little_as_in_normal_walking(baseline, skeleton):
    """Pelvis pitch range <= 4 deg and trunk (pelvis + spine) range <= 5 deg over the step,
    between the samples too (the bound is on the control points)."""
    for q in (baseline.motion.q, _dense(skeleton, baseline)[1]):
        pelvis, trunk = np.degrees(q[:, 2]), np.degrees(q[:, 2] + q[:, 3])
        assert np.ptp(pelvis) <= 4.0 + 1e-6
        assert np.ptp(trunk) <= 5.0 + 1e-6
        assert np.ptp(np.degrees(q[:, 3])) > 1.0  # the spine still moves


def test_objective_is_effort_plus_leg_discomfort(baseline, skeleton):
    """The discomfort term is what the docstring says: at the solution, raising c_j by 1
    raises the objective by int sum_legs (q_i / (q_i^U - q_i^L))^2 dt, computed here from the
    sampled joint angles with the trapezoid rule."""
    import casadi as ca

    from deliversim.tasks.carry import LEG_DOFS

    pb = baseline.problem
    f = ca.Function("f", [pb.nlp["x"], pb.nlp["p"]], [pb.nlp["f"]])
    x = baseline.result.x
    params = dict(baseline.params)
    f0 = float(f(x, pb.pack_params(params)))
    params["discomfort_weight"] = baseline.params["discomfort_weight"] + 1.0
    f1 = float(f(x, pb.pack_params(params)))
    legs = list(LEG_DOFS)
    rng = skeleton.q_upper[legs] - skeleton.q_lower[legs]
    m = baseline.motion
    expected = np.trapezoid(np.sum((m.q[:, legs] / rng) ** 2, axis=1), m.time)
    assert f1 - f0 == pytest.approx(expected, rel=1e-9)
    assert baseline.result.objective == pytest.approx(f0, rel=1e-9)
    assert baseline.result.effort < f0  # effort + c_j * discomfort + force regularisation


def test_mirrored_steps_are_continuous(baseline):
    two = mirrored_steps(baseline.motion, baseline.extra["step_length_m"], 2)
    n = len(baseline.motion.time)
    assert len(two.time) == 2 * n - 1
    np.testing.assert_allclose(np.diff(two.time), np.diff(two.time)[0], rtol=1e-9)
    assert np.abs(np.diff(two.q[:, 0])).max() < 0.1  # no jump in global_y
    np.testing.assert_allclose(two.q[n - 1], baseline.motion.q[-1], atol=1e-12)


@pytest.fixture(scope="module")
def trend_cases(skeleton, baseline):
    """The thesis cases, each solved from a neighbouring seed (its own is excluded)."""
    out = {("80", 1.2): baseline}
    for case, weight, speed in (("160", 160.0, 1.2), ("80", 80.0, 1.0), ("80", 80.0, 1.4)):
        settings = CarrySettings.for_model("thesis", weight=weight, speed=speed)
        out[(case, speed)] = solve_carry(skeleton, settings, exclude_seeds=(f"carry__{case}N_{speed}",))
    return out


def test_trend_cases_converge_from_other_seeds(trend_cases):
    for case, o in trend_cases.items():
        assert o.result.success and o.result.max_violation <= 1e-6, case
        assert o.result.start.startswith(("seed", "blend of seeds")), (case, o.result.start)
        assert f"carry__{case[0]}N_{case[1]}" not in o.result.start


def test_trend_heavier_box_larger_elbow_torque_and_the_shoulder_carries_it(trend_cases, skeleton):
    """Thesis trend: a heavier box, a larger peak elbow torque; and the box's weight is carried
    at the shoulder: over the step the mean shoulder torque changes by the change of the
    static moment of box and arm about the shoulder (weights times their mean fore-aft levers
    shoulder -> hand, -> upper arm and forearm centres of mass), within 5%. The arm's own
    moment counts because the two optima hold the arm differently (the 160 N box with the
    hand 19 cm above the elbow, the 80 N one 3 cm)."""
    motions = {w: trend_cases[(w, 1.2)].motion for w in ("160", "80")}
    heavy, light = (motions[w].peak_torques()["elbow"] for w in ("160", "80"))
    assert heavy > light + 5.0  # N m, far beyond the solver's tolerances
    g = skeleton.gravity

    def mean_shoulder_and_static_moment(m):
        P = m.points()

        def lever(point):
            return np.trapezoid(P[point][:, 0] - P["shoulder"][:, 0], m.time) / m.duration

        static = g * (m.box_mass[0] * lever("hand") + skeleton.bodies[4].mass * lever("com_upper_arm")
                      + skeleton.bodies[5].mass * lever("com_forearm"))
        return np.trapezoid(m.tau[:, 4], m.time) / m.duration, static

    (tau_h, mom_h), (tau_l, mom_l) = (mean_shoulder_and_static_moment(motions[w]) for w in ("160", "80"))
    assert -(tau_h - tau_l) == pytest.approx(mom_h - mom_l, rel=0.05)


def test_box_is_carried_level_and_at_its_offset(baseline, skeleton):
    """The box keeps its orientation (forearm angle) and stays within BOX_BAND of its offset."""
    from deliversim.tasks.carry import BOX_BAND

    m = baseline.motion
    forearm = m.q[:, 2:6].sum(axis=1)
    assert np.ptp(forearm) < 1e-9
    assert forearm[0] == pytest.approx(baseline.extra["box_angle_rad"], abs=1e-9)
    pts = m.points()
    rel = pts["hand"] - pts["pelvis"]
    d, h = baseline.extra["box_offset_m"]
    assert np.abs(rel[:, 0] - d).max() <= BOX_BAND + 1e-7
    assert np.abs(rel[:, 1] - h).max() <= BOX_BAND + 1e-7


def test_trend_faster_walking_larger_peak_vertical_grf(trend_cases):
    def peak(o):
        g = o.motion.grf()
        return max(g["r"][:, 1].max(), g["l"][:, 1].max())

    assert peak(trend_cases[("80", 1.0)]) < peak(trend_cases[("80", 1.2)]) < peak(trend_cases[("80", 1.4)])


@pytest.mark.parametrize(
    "kw, msg",
    [
        ({"speed": 0.0}, "speed"),
        ({"speed": -1.0}, "speed"),
        ({"speed": 3.0}, "speed"),
        ({"step_length": 2.0}, "step length"),
        ({"step_length": 0.05}, "step length"),
        ({"weight": -5.0}, "weight"),
        ({"discomfort": -0.1}, "discomfort"),
    ],
)
def test_bad_carry_settings_refused(kw, msg):
    from deliversim.cli_errors import UsageError

    with pytest.raises(UsageError, match=msg):
        CarrySettings.for_model("thesis", **kw).validate()


def test_contact_keys_order_matches_mirror():
    # mirror_forces swaps the first 6 and the last 6 force entries: the right points come first.
    assert [s for s, _ in CONTACT_KEYS] == ["r"] * 3 + ["l"] * 3


def test_the_step_is_built_once_however_its_landing_is_passed(skeleton, baseline):
    """A delivery's prepare() builds carry_problem(skel, n); solve_carry asks for
    carry_problem(skel, n, False): the same object, not a second 10 s build."""
    n = CarrySettings.for_model("thesis").numerics
    misses = carry_problem.cache_info().misses
    assert carry_problem(skeleton, n) is carry_problem(skeleton, n, False) is carry_problem(skeleton, n, 0)
    assert carry_problem.cache_info().misses == misses
