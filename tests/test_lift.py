"""Lifting and unloading (thesis chapter 4): every thesis case solved with real IPOPT and
checked against the physics it must satisfy, the thesis's trends, bad input and failures.

The lift NLP is built once per session (lift_problem is cached, ~4-5 s); each case then
solves in about a second, so all thesis cases run in the default suite.
"""

from __future__ import annotations

import numpy as np
import pytest

from deliversim.cli_errors import UsageError
from deliversim.dynamics.functions import CONTACT_KEYS
from deliversim.dynamics.numeric import inverse_dynamics
from deliversim.model.skeleton import ACTUATED_DOFS, DOF_NAMES, SIDES
from deliversim.tasks.contact import BOX_CLEARANCE
from deliversim.tasks.dense import evaluate_phase, max_root_residual
from deliversim.tasks.lift import SolveFailedError, lift_problem, solve_lift
from deliversim.tasks.settings import (
    REACH_TOL,
    REACHABLE,
    THESIS_LIFT_CASES,
    UNLOAD_DEFAULTS,
    LiftSettings,
    Numerics,
    reach_gap,
)

THESIS_CASES = THESIS_LIFT_CASES
UNLOAD = LiftSettings(**UNLOAD_DEFAULTS)  # the baseline lift, reversed (deliversim unload)
MAIN_JOINTS = ("spine", "shoulder", "elbow", "hip_r", "knee_r", "ankle_r")


@pytest.fixture(scope="module")
def skel(skeleton):
    """The session's Skeleton: lift_problem is cached per skeleton, so one instance means
    one build (a fresh load_skeleton() would rebuild the NLP)."""
    return skeleton


@pytest.fixture(scope="module")
def solved(skel):
    """solved(name) -> PhaseOutcome of a thesis case (or 'unload'), solved once per module."""
    cache = {}

    def get(name: str):
        if name not in cache:
            phase = "unload" if name == "unload" else "lift"
            cache[name] = solve_lift(skel, _settings(name), phase=phase)
        return cache[name]

    return get


def _settings(name: str) -> LiftSettings:
    return UNLOAD if name == "unload" else THESIS_CASES[name]


# ---------------------------------------------------------------------- acceptance, per case
CASES = [*THESIS_CASES, "unload"]


@pytest.mark.parametrize("name", CASES)
def test_case_converges_with_tiny_violation(name, solved):
    r = solved(name).result
    assert r.success and r.status == "Solve_Succeeded", (r.status, r.max_violation, r.worst_constraint)
    assert r.max_violation <= 1e-6
    assert r.iterations < 200
    assert r.duration == _settings(name).duration


@pytest.mark.parametrize("name", CASES)
def test_hand_is_at_the_box_at_both_ends_and_at_rest(name, solved):
    m, s = solved(name).motion, _settings(name)
    box = m.box_position()
    assert np.abs(box[0] - [s.d1, s.h1]).max() < 1e-3
    assert np.abs(box[-1] - [s.d2, s.h2]).max() < 1e-3
    assert np.abs(m.qd[[0, -1]]).max() < 1e-9  # at rest (rad/s, m/s)
    assert m.time[0] == 0.0 and m.time[-1] == pytest.approx(s.duration)
    np.testing.assert_allclose(m.box_mass, s.weight / m.skeleton.gravity)


@pytest.mark.parametrize("name", CASES)
def test_center_of_pressure_is_inside_each_foot_at_every_sample(name, solved):
    m = solved(name).motion
    pts, cop = m.points(), m.cop()
    for s in SIDES:
        assert np.all(np.isfinite(cop[s])), "both feet carry load at every sample"
        heel, toe = pts[f"heel_{s}"][:, 0], pts[f"toe_{s}"][:, 0]
        assert np.all(cop[s] >= heel - 1e-9) and np.all(cop[s] <= toe + 1e-9)


@pytest.mark.parametrize("name", CASES)
def test_vertical_grf_averages_to_body_plus_box_weight(name, solved):
    """Over a motion at rest at both ends the mean vertical GRF is (body + box) g:
    the impulse of the net force equals the change of momentum, zero."""
    m, s = solved(name).motion, _settings(name)
    grf = m.grf()
    fz = grf["r"][:, 1] + grf["l"][:, 1]
    mean = np.trapezoid(fz, m.time) / m.duration
    weight = m.skeleton.total_mass * m.skeleton.gravity + s.weight
    assert mean == pytest.approx(weight, rel=0.01)


@pytest.mark.parametrize("name", CASES)
def test_dynamics_balance_and_limits_hold_at_every_sample(name, skel, solved):
    """Recomputed independently of the NLP: the torques are the inverse dynamics of the
    motion under the predicted contact forces and the box; the root residual vanishes (no
    hand of god); torques, joint angles, normal forces and friction within their limits."""
    m = solved(name).motion
    tau = inverse_dynamics(skel, m.q, m.qd, m.qdd, box_mass=float(m.box_mass[0]), f_contact=m.f_contact)
    np.testing.assert_allclose(tau, m.tau, rtol=0, atol=1e-8)
    assert np.abs(tau[:, :3]).max() < 1e-6  # N, N, N m
    act = list(ACTUATED_DOFS)
    assert np.all(m.tau[:, act] >= skel.tau_lower[act] - 1e-6)
    assert np.all(m.tau[:, act] <= skel.tau_upper[act] + 1e-6)
    assert np.all(m.q >= skel.q_lower - 1e-9) and np.all(m.q <= skel.q_upper + 1e-9)
    fy, fz = m.f_contact[:, 0::2], m.f_contact[:, 1::2]
    assert fz.min() >= -1e-9  # the floor only pushes
    assert np.all(np.abs(fy) <= skel.friction * fz + 1e-6)  # friction cone, per point


@pytest.mark.parametrize("name", CASES)
def test_balanced_within_one_percent_between_the_samples(name, skel, solved):
    """Issue 15 item 2 in every thesis case: the root residual between the samples, at
    1 kHz from the solution, within 1 % of the body weight (at most 6.3 N, the 0.6 s lift)."""
    o = solved(name)
    m = evaluate_phase(o, np.linspace(0.0, o.result.duration, 1001))
    assert max_root_residual(m) <= 0.01 * skel.total_mass * skel.gravity


def test_the_thesis_collocation_stays_selectable(skel):
    """[numerics] n_samples = 25, balance_checks = 0: balanced at the samples only, as in
    the thesis; its knots fall between samples, where the residual reaches 2 % of the body
    weight (docs/findings/smooth_walking.md), what the default grid removes."""
    o = solve_lift(skel, LiftSettings(numerics=Numerics(n_samples=25, balance_checks=0)))
    pb = o.problem
    assert pb.layout.n_balance == 0 and "root_residual_between" not in pb.g_names
    assert np.abs(o.result.tau[:, :3]).max() < 1e-6
    m = evaluate_phase(o, np.linspace(0.0, o.result.duration, 1001))
    assert max_root_residual(m) > 0.015 * skel.total_mass * skel.gravity


@pytest.mark.parametrize("name", CASES)
def test_feet_stay_planted_and_the_box_clear_of_the_body(name, solved):
    m = solved(name).motion
    pts = m.points()
    for s, n in CONTACT_KEYS:
        p = pts[f"{n}_{s}"]
        assert np.abs(p - p[0]).max() < 1e-9 and np.abs(p[:, 1]).max() < 1e-9, f"{n}_{s}"
    for point, r in BOX_CLEARANCE.items():
        d = np.linalg.norm(pts["hand"] - pts[point], axis=1)
        assert d.min() >= r - 1e-6, point


def test_summary_has_the_solver_facts(solved):
    out = solved("baseline")
    s = out.summary()
    r = out.result
    assert s["status"] == r.status and s["success"] is True
    assert s["iterations"] == r.iterations and s["max_constraint_violation"] == r.max_violation
    assert s["duration_s"] == 1.0 and s["wall_time_s"] > 0 and s["build_time_s"] > 0
    assert set(s["peak_torques"]) == set(DOF_NAMES)
    assert s["objective"] == pytest.approx(r.objective)


# ---------------------------------------------------------------------- thesis trends
def _peak(solved, name: str, joint: str) -> float:
    return solved(name).motion.peak_torques()[joint]


def _grf_z(solved, name: str) -> np.ndarray:
    g = solved(name).motion.grf()
    return g["r"][:, 1] + g["l"][:, 1]


def test_heavier_box_needs_larger_torques(solved):
    """Thesis Figs 4.7-4.9: 'heavy box results in larger joint torques' (80 N vs 40 N)."""
    for j in MAIN_JOINTS:
        assert _peak(solved, "baseline", j) > _peak(solved, "40N", j), j


def test_faster_lift_needs_larger_torques(solved):
    """Thesis Figs 4.14-4.16: 'fast lifting also has larger joint torques' (0.6 s vs 1.0 s
    and 1.4 s). The right knee is the exception: its peak at 1.4 s (about 21 N m, at t = 0,
    where 'at rest' fixes the velocities but leaves the accelerations free) exceeds the 0.6 s
    one (about 15 N m). The thesis itself notes that 'the knee torques show much greater
    variance between lifting runs' (section 4.3); that the 1.4 s optimum is the model's
    answer and not a solver artefact is checked by the warm-start test below."""
    for j in ("spine", "shoulder", "elbow", "hip_r", "ankle_r"):
        assert _peak(solved, "0.6s", j) > _peak(solved, "baseline", j), j
        assert _peak(solved, "0.6s", j) > _peak(solved, "1.4s", j), j
    assert _peak(solved, "0.6s", "knee_r") > _peak(solved, "baseline", "knee_r")  # holds against 1.0 s


def test_slow_lift_optimum_is_found_again_from_other_starts(skel, solved):
    """Re-solving the 1.4 s lift from the 1.0 s and 0.6 s optima lands on the same optimum
    (objective and the right-knee peak of the exception above)."""
    s = THESIS_CASES["1.4s"]
    pb = lift_problem(skel, s.numerics, False)
    params = {"duration": s.duration, "box_mass": s.weight / skel.gravity, "ankle_y": [0.0, 0.0],
              "box_start": [s.d1, s.h1], "box_end": [s.d2, s.h2]}
    ref = solved("1.4s").result
    for start in ("baseline", "0.6s"):
        r = pb.solve(params, solved(start).result.x)
        assert r.success
        assert r.objective == pytest.approx(ref.objective, rel=1e-6)
        assert np.abs(r.tau[:, 7]).max() == pytest.approx(np.abs(ref.tau[:, 7]).max(), rel=1e-3)


def test_speed_changes_the_grf_more_than_the_box_locations(solved):
    """Section 4.3: 'varying the speed has a larger impact on GRF compared to varying box
    locations' (all cases share the 25-sample normalised time grid)."""
    base = _grf_z(solved, "baseline")
    location = np.abs(_grf_z(solved, "case2") - base).max()
    for speed in ("0.6s", "1.4s"):
        assert np.abs(_grf_z(solved, speed) - base).max() > 2 * location


def test_fast_lift_strategy_differs_most(solved):
    """Section 4.3: 'the fast lifting strategy is very different from normal and slow speed
    liftings. However, the latter two have similar lifting strategies' (RMS joint angle
    difference over normalised time)."""
    def dist(a, b):
        return np.sqrt(np.mean((solved(a).motion.q[:, 3:] - solved(b).motion.q[:, 3:]) ** 2))

    assert dist("baseline", "1.4s") < dist("0.6s", "baseline")
    assert dist("baseline", "1.4s") < dist("0.6s", "1.4s")


# ---------------------------------------------------------------------- unloading from a state
def test_unload_from_a_given_state_starts_there(skel, solved):
    """With start_state (as in the delivery) the unload starts exactly at the previous
    phase's final state: here the baseline lift's end, holding the box at (0.2, 1.0)."""
    lift = solved("baseline").motion
    q0, qd0 = lift.q[-1], lift.qd[-1]
    out = solve_lift(skel, UNLOAD, phase="unload", start_state=(q0, qd0))
    m = out.motion
    assert out.result.success and out.result.max_violation <= 1e-6
    np.testing.assert_allclose(m.q[0], q0, atol=1e-9)
    np.testing.assert_allclose(m.qd[0], qd0, atol=1e-9)
    assert np.abs(m.box_position()[-1] - [UNLOAD.d2, UNLOAD.h2]).max() < 1e-3
    assert set(m.phase) == {"unload"}


# ---------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"weight": -5.0}, r"weight = -5 N is out of range; allowed: \[0, 300\] N"),
        ({"weight": 1e4}, r"weight = 10000 N is out of range; allowed"),
        ({"duration": 0.0}, r"duration = 0 s is out of range; allowed: \[0.3, 5\] s"),
        ({"duration": -1.0}, r"duration = -1 s is out of range; allowed"),
        ({"h1": -0.1}, r"h1 = -0.1 m puts the box below the floor; allowed: \[0, 1.8\] m"),
        ({"h2": -0.01}, r"h2 = -0.01 m puts the box below the floor; allowed"),
        ({"d1": float("nan")}, r"d1 = nan m is out of range; allowed"),
        ({"d2": 2.0}, r"d2 = 2 m is out of range; allowed: \[-0.2, 0.9\] m"),
    ],
)
def test_out_of_range_inputs_are_refused_in_one_line(change, match, skel):
    s = LiftSettings(**change)
    with pytest.raises(UsageError, match=match) as e:
        s.validate()
    assert "\n" not in str(e.value)
    with pytest.raises(UsageError, match=match):
        solve_lift(skel, s)


@pytest.mark.parametrize(
    ("change", "which"),
    [
        ({"d1": 0.8, "h1": 0.0}, "d1 = 0.8 m, h1 = 0 m"),  # on the floor far ahead
        ({"d2": 0.0, "h2": 1.8}, "d2 = 0 m, h2 = 1.8 m"),  # above the raised hand
        ({"d2": 0.9, "h2": 1.5}, "d2 = 0.9 m, h2 = 1.5 m"),
    ],
)
def test_box_out_of_reach_is_refused_before_any_solve(change, which, skel):
    s = LiftSettings(**change)
    s.validate()  # inside the ranges: only the body can tell
    with pytest.raises(UsageError, match=f"box at {which} is out of reach.*allowed: a location") as e:
        s.validate(skel)
    assert "\n" not in str(e.value)
    with pytest.raises(UsageError, match="out of reach"):
        solve_lift(skel, s)


def test_reach_check_accepts_the_region_it_names(skel):
    """The error message names a region the hand reaches everywhere; every thesis location
    is reachable; a reachable box is refused by nothing but the solve itself."""
    (d_lo, d_hi), (h_lo, h_hi) = REACHABLE
    for d in np.linspace(d_lo, d_hi, 8):
        for h in np.linspace(h_lo, h_hi, 8):
            assert reach_gap(skel, d, h) <= REACH_TOL, (d, h)
    for s in [*THESIS_CASES.values(), UNLOAD]:
        s.validate(skel)
    # Just out of reach: the gap is a distance (m), about what the hand misses by.
    assert 0.1 < reach_gap(skel, 0.8, 0.0) < 0.3


# ---------------------------------------------------------------------- failed solves
def test_failed_solve_raises_with_status_and_violation(skel, monkeypatch):
    """Three IPOPT iterations cannot converge from the guess: the failure is raised, not returned."""
    monkeypatch.setenv("DELIVERSIM_SEEDS", "0")  # the stored seed would converge in 0 iterations
    s = LiftSettings(numerics=Numerics(max_iter=3))
    with pytest.raises(SolveFailedError) as e:
        solve_lift(skel, s)
    r = e.value.result
    assert not r.success and r.status == "Maximum_Iterations_Exceeded" and r.iterations == 3
    assert r.max_violation > 1e-6
    msg = str(e.value)
    assert "lift solve failed: status Maximum_Iterations_Exceeded" in msg
    assert f"max constraint violation {r.max_violation:.2e}" in msg and "after 3 iterations" in msg


def test_a_solve_with_its_own_upper_constraint_bounds_is_judged_against_them(solved):
    """CompiledPhase.solve(ubg=...) replaces the upper constraint bounds for one solve (the
    start transition's first cold solve releases the box-below-chin rows this way): a
    tightened upper torque bound on the hips holds in the result, success is judged
    against it, and the first optimum breaks it."""
    o = solved("baseline")
    pb, r = o.problem, o.result
    p = pb.pack_params(o.params)
    S = pb.layout.n_samples
    rows = np.flatnonzero(np.array(pb.g_names) == "torque_limits")  # (S, 11) column-major: joint by joint
    hip = rows[ACTUATED_DOFS.index(DOF_NAMES.index("hip_r")) * S:][:S]
    g = np.asarray(pb.g_fn(r.x, p)[0]).ravel()
    assert g[hip].max() > 0.1  # the hips push up to a tenth of their range and more
    cap = pb.ubg.copy()
    cap[hip] = 0.8 * g[hip].max()
    tight = pb.solve(o.params, r.x, ubg=cap)
    assert tight.success and tight.objective > r.objective
    assert np.asarray(pb.g_fn(tight.x, p)[0]).ravel()[hip].max() <= cap[hip].max() + 1e-7
    assert pb.violation(r.x, p, cap)[0] > 1.0  # N m: the first optimum breaks the cap
    assert pb.violation(r.x, p)[0] <= 1e-6
