"""The solution between the optimisation's samples (issue 15): the dense output, its
consistency, the root residual between samples and smooth contact forces."""

from __future__ import annotations

import numpy as np
import pytest

from deliversim.dynamics.functions import dynamics_functions
from deliversim.jobs import summary
from deliversim.motion.io import read_trajectory_csv, write_trajectory_csv
from deliversim.tasks.carry import CarrySettings, carry_numerics, solve_carry
from deliversim.tasks.deliver import DeliverySettings, solve_delivery
from deliversim.tasks.dense import OUTPUT_RATE, evaluate_phase, max_root_residual
from deliversim.tasks.settings import Numerics
from deliversim.tasks.transition import transition_numerics

CASES = {
    "human": DeliverySettings(),  # the default (tasks.walking_model)
    "thesis": DeliverySettings.for_model("thesis"),
    "thesis_mid_stance": DeliverySettings.for_model("thesis", landing="heel", join="mid_stance"),  # every join C2
}


@pytest.fixture(scope="module", params=list(CASES))
def delivery(skeleton, request):
    """The default delivery (the human model's), the thesis's and the thesis's joined at
    mid-stance."""
    return solve_delivery(skeleton, CASES[request.param])


@pytest.fixture(scope="module")
def dense(delivery):
    return delivery.dense_motion()


def _weight(skel) -> float:
    return skel.total_mass * skel.gravity


def test_output_is_a_uniform_grid_of_at_least_100_hz(dense, delivery):
    dt = np.diff(dense.time)
    assert OUTPUT_RATE >= 100.0
    assert np.allclose(dt[:-1], 1.0 / OUTPUT_RATE, atol=1e-12) and 0 < dt[-1] <= 1.0 / OUTPUT_RATE + 1e-12
    total = sum(o.result.duration for o, _, _, _ in delivery.parts)
    assert dense.time[0] == 0.0 and abs(dense.time[-1] - total) < 1e-9
    assert dense.phases == ["lift", "transition_1", "carry", "transition_2", "unload"]


def test_every_row_is_the_inverse_dynamics_of_its_state_and_forces(dense, skeleton, tmp_path):
    """Through trajectory.csv: the torques of each row are the inverse dynamics of that row's
    q, qd, qdd with that row's contact forces and box."""
    write_trajectory_csv(dense, tmp_path / "trajectory.csv")
    m = read_trajectory_csv(tmp_path / "trajectory.csv", skeleton)
    fn = dynamics_functions(skeleton).inverse_dynamics.map(len(m.time))
    tau = np.asarray(fn(m.q.T, m.qd.T, m.qdd.T, m.box_mass[None, :], m.f_contact.T, np.zeros((6, len(m.time))))).T
    assert np.max(np.abs(tau[:, 3:] - m.tau[:, 3:])) < 1e-6 * max(1.0, np.abs(m.tau[:, 3:]).max()) + 1e-5



def test_q_qd_qdd_agree_with_their_finite_differences(delivery):
    """In every phase qd and qdd are the central differences of q and qd (step 1e-5 s; the
    error h^2 q'''/6 is ~1e-6 at the transitions' 2e4 rad/s^3)."""
    h = 1e-5
    for o, _, _, name in delivery.parts:
        t = np.linspace(2 * h, o.result.duration - 2 * h, 97)
        m, lo, hi = (evaluate_phase(o, t + d, name) for d in (0.0, -h, h))
        assert np.abs((hi.q - lo.q) / (2 * h) - m.qd).max() < 1e-4 * max(1.0, np.abs(m.qd).max()), name
        # qdd has kinks at the knots (cubic splines): a central difference across one is off
        # by h/2 times the jump of the third derivative (~0.08 rad/s^2 in the stop)
        assert np.abs((hi.qd - lo.qd) / (2 * h) - m.qdd).max() < 1e-3 * max(1.0, np.abs(m.qdd).max()), name


# Issue 15 item 2: every row balanced within 1 % of the body weight. Zero at the samples,
# bounded at a balance point between each two (Numerics.balance_checks, balance_tolerance);
# before, 2-5 % between the samples (docs/findings/smooth_walking.md).
RESIDUAL_BW = 0.01


def _at_1khz(o, name):
    """A solved phase evaluated from the solution at 1 kHz, five times the output's rate."""
    return evaluate_phase(o, np.linspace(0.0, o.result.duration, int(o.result.duration * 1000) + 1), name)


def test_every_phase_is_balanced_within_one_percent_between_samples_and_exactly_at_them(delivery, skeleton):
    """Root residual force (N) and moment (N m per metre of the body weight's lever) in
    every phase at 1 kHz within 1 % of the body weight (7.85 N), and zero at the samples."""
    w = _weight(skeleton)
    for o, _, _, name in delivery.parts:
        m = _at_1khz(o, name)
        assert max_root_residual(m) <= RESIDUAL_BW * w, name
        assert np.abs(m.tau[:, 2]).max() <= RESIDUAL_BW * w, name
        assert np.abs(o.result.tau[:, :3]).max() < 1e-6, name


def test_the_balance_points_bound_what_the_output_shows_there(delivery, skeleton):
    """The constraint at the balance points is the dense output's own residual there (the
    same splines, the same linear forces), and within its band."""
    from deliversim.tasks.problem import check_points

    w = _weight(skeleton)
    for o, _, _, name in delivery.parts:
        pb, lay = o.problem, o.problem.layout
        assert lay.n_balance == lay.n_samples - 1, name
        g, unit = (np.asarray(v).ravel() for v in pb.g_fn(o.result.x, pb.pack_params(o.params)))
        rows = np.array(pb.g_names) == "root_residual_between"
        constrained = (g * unit)[rows].reshape((lay.n_balance, 3), order="F")
        s_b = check_points(lay.n_samples, lay.balance_per_interval)
        shown = evaluate_phase(o, s_b * o.result.duration, name).tau[:, :3]
        assert np.abs(constrained - shown).max() < 1e-6, name
        assert np.abs(shown).max() <= Numerics().balance_tolerance * w + 1e-6, name


def test_no_joint_sits_at_its_limit_in_walking_and_the_spine_headline_is_the_lift_s(dense):
    """Issue 15 item 6, on the dense output of the default delivery: no joint reaches
    AT_LIMIT_SHARE of its strength in a walking phase (the left hip reached 126 % between
    the start's samples on two samples per knot interval; now at most 83 %, the right knee
    in the carrying step), and the spine's peak moment is the lift's or the unload's."""
    from deliversim.ergonomics.summary import ergonomic_summary

    e = ergonomic_summary(dense)
    assert e["headline"]["at_limit"] == {}
    walking = ("transition_1", "carry", "transition_2")
    spine = {p: v["spine"]["peak_abs_Nm"] for p, v in e["phases"].items()}
    assert e["headline"]["spine_peak_Nm"] == pytest.approx(max(spine["lift"], spine["unload"]), rel=0.05)
    assert max(spine[p] for p in walking) < max(spine["lift"], spine["unload"])


@pytest.mark.parametrize("delivery", ["human", "thesis", "thesis_mid_stance"], indirect=True)
def test_every_walking_joint_keeps_a_tenth_of_its_strength_in_reserve(dense):
    """The margin of item 6 on the default delivery's dense output: every joint below 0.9 of
    its strength in the walking phases (the human delivery's start's left toes at 0.85 since its
    discomfort weight and first step, 0.936 before: docs/findings/carrying.md, "The start's
    discomfort weight and its first step")."""
    from deliversim.ergonomics.summary import ergonomic_summary

    e = ergonomic_summary(dense)
    walking = ("transition_1", "carry", "transition_2")
    assert max(max(j["peak_share"] for j in e["phases"][p]["joints"].values()) for p in walking) < 0.9


PELVIS_HUMAN_ACCELERATION = 20.0  # rad/s^2: the pelvis tilts ~4 deg over a stride (~5 rad/s^2 at its harmonics)


def test_the_pelvis_does_not_rock_from_knot_to_knot_in_walking(delivery):
    """At 1 kHz in every walking phase the pelvis pitch accelerates less than
    PELVIS_HUMAN_ACCELERATION; without Numerics.pelvis_acceleration the optimum rocked it
    +-4 deg at 8 Hz (290 rad/s^2 in the start, 68 in the carrying step), the spine
    counter-rotating, for 1 % of the objective (docs/findings/smooth_walking.md)."""
    assert carry_numerics().pelvis_acceleration > 0 and transition_numerics("start").pelvis_acceleration > 0
    for o, _, _, name in delivery.parts:
        if name in ("transition_1", "carry", "transition_2"):
            m = evaluate_phase(o, np.linspace(0.0, o.result.duration, int(o.result.duration * 1000) + 1), name)
            assert np.abs(m.qdd[:, 2]).max() < PELVIS_HUMAN_ACCELERATION, name

@pytest.mark.slow
@pytest.mark.parametrize(("weight", "speed"), [(80.0, 1.0), (80.0, 1.4), (160.0, 1.2)])
def test_the_other_cases_carrying_steps_are_balanced_within_one_percent(skeleton, weight, speed):
    """The thesis's other carrying cases (seeded), at 1 kHz: within 1 % of the body weight."""
    out = solve_carry(skeleton, CarrySettings.for_model("thesis", weight=weight, speed=speed))
    assert max_root_residual(_at_1khz(out, "carry")) <= RESIDUAL_BW * _weight(skeleton)


def test_summary_reports_the_largest_root_residual(dense, delivery, skeleton):
    info = summary(skeleton, "deliver", DeliverySettings.for_model("thesis").as_dict(), dense, delivery.summary())
    assert info["max_root_residual_N"] == pytest.approx(max_root_residual(dense))
    assert info["output_rate_Hz"] == pytest.approx(OUTPUT_RATE)
    assert set(info["max_root_residual_N_per_phase"]) == set(dense.phases)



def test_contact_forces_are_continuous_at_touch_down_and_lift_off(skeleton):
    """The carrying step's landing foot takes its load from zero, the trailing foot leaves
    the floor at zero, and the vertical GRF has no jump: it changes by less than 5 % of the
    weight between rows 1 ms apart (at most 2.4 % here; before, the landing foot took 492 N
    at its first sample)."""
    out = solve_carry(skeleton, CarrySettings.for_model("thesis"))
    r = out.result
    f = r.f_contact
    assert np.abs(f[0, 0:6]).max() < 1e-6  # the right heel strikes at s = 0 unloaded
    assert np.abs(f[-1, 6:12]).max() < 1e-6  # the left lands at s = 1 unloaded
    s = np.linspace(0.0, 1.0, len(f))
    toe_off = np.argmin(np.abs(s - 0.2))
    assert np.abs(f[toe_off, 6:12]).max() < 1e-6
    m = evaluate_phase(out, np.arange(0.0, r.duration, 1e-3))
    fz = m.f_contact[:, 1::2].reshape(len(m.time), 2, 3).sum(axis=2)
    assert np.abs(np.diff(fz, axis=0)).max() < 0.05 * _weight(skeleton)


@pytest.mark.parametrize(("weight", "speed"), [(80.0, 1.0), (80.0, 1.4), (160.0, 1.2)])
def test_the_other_cases_deliveries_are_balanced_and_their_pelvis_steady(skeleton, weight, speed):
    """Items 2 and 4's other cases (stored chains): every phase within 1 % of the body
    weight at 1 kHz, force and moment (at most 0.83 %), and the walking phases' pelvis
    below PELVIS_HUMAN_ACCELERATION."""
    w = _weight(skeleton)
    out = solve_delivery(skeleton, DeliverySettings.for_model("thesis", weight=weight, speed=speed))
    for o, _, _, name in out.parts:
        m = _at_1khz(o, name)
        assert max_root_residual(m) <= RESIDUAL_BW * w and np.abs(m.tau[:, 2]).max() <= RESIDUAL_BW * w, name
        if name in ("transition_1", "carry", "transition_2"):
            assert np.abs(m.qdd[:, 2]).max() < PELVIS_HUMAN_ACCELERATION, name
