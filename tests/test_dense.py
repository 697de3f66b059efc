"""The solution between the optimisation's samples (issue 15): the dense output, its
consistency, the root residual between samples and smooth contact forces."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from deliversim.dynamics.functions import dynamics_functions
from deliversim.jobs import summary
from deliversim.motion.io import read_trajectory_csv, write_trajectory_csv
from deliversim.tasks.carry import CarrySettings, solve_carry
from deliversim.tasks.deliver import DeliverySettings, solve_delivery
from deliversim.tasks.dense import OUTPUT_RATE, evaluate_phase, max_root_residual


@pytest.fixture(scope="module")
def delivery(skeleton):
    return solve_delivery(skeleton, DeliverySettings())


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


# The walking phases have four samples per knot interval; between them the root residual
# stays within DEFAULT_RESIDUAL_BW (it was 0.29 with forces jumping at touch-down, 0.115 on
# two samples per knot interval). Seven per knot interval keep it within 1 % (the slow
# test below; docs/findings/smooth_walking.md).
DEFAULT_RESIDUAL_BW = 0.05


def _residual(dense, phase) -> float:
    return float(np.abs(dense.tau[dense.phase == phase, :2]).max())


def test_root_residual_between_samples_is_small_and_zero_at_the_samples(dense, delivery, skeleton):
    """Carrying steps and the stop within DEFAULT_RESIDUAL_BW between samples (21 and 29 N at
    the defaults), the lift and the unload within 3 % (16 and 14 N); zero at the samples."""
    w = _weight(skeleton)
    for phase in ("carry", "transition_2"):
        assert _residual(dense, phase) <= DEFAULT_RESIDUAL_BW * w, phase
    for phase in ("lift", "unload"):
        assert _residual(dense, phase) <= 0.03 * w, phase
    for o, _, _, _ in delivery.parts:
        assert np.abs(o.result.tau[:, :2]).max() < 1e-6


def test_start_transition_residual_between_samples_is_small(dense, skeleton):
    """Four samples per knot interval, as in the carrying step: 39 N (5.0 %; 225 N on two,
    docs/findings/smooth_walking.md)."""
    assert _residual(dense, "transition_1") <= DEFAULT_RESIDUAL_BW * _weight(skeleton)


def test_no_joint_sits_at_its_limit_in_walking_and_the_spine_headline_is_the_lift_s(dense):
    """Issue 15 item 6, on the dense output of the default delivery: no joint reaches
    AT_LIMIT_SHARE of its strength in a walking phase (the left hip reached 126 % between
    the start's samples on two samples per knot interval; now at most 83 %, the right knee
    in the carrying step), and the spine's peak moment is the lift's or the unload's."""
    from deliversim.ergonomics.summary import ergonomic_summary

    e = ergonomic_summary(dense)
    assert e["headline"]["at_limit"] == {}
    walking = ("transition_1", "carry", "transition_2")
    assert max(max(j["peak_share"] for j in e["phases"][p]["joints"].values()) for p in walking) < 0.9
    spine = {p: v["spine"]["peak_abs_Nm"] for p, v in e["phases"].items()}
    assert e["headline"]["spine_peak_Nm"] == pytest.approx(max(spine["lift"], spine["unload"]), rel=0.05)
    assert max(spine[p] for p in walking) < max(spine["lift"], spine["unload"])


@pytest.mark.slow
def test_seven_samples_per_knot_interval_keep_the_residual_within_one_percent(skeleton):
    """The carrying step on a dense grid (docs/findings/smooth_walking.md: six per knot
    interval give 1.05 % in the lower optimum that the cold start now finds), from the
    automatic guess (through the two-samples-per-knot problem)."""
    num = replace(CarrySettings().numerics, n_samples=71, checks_per_interval=1)
    out = solve_carry(skeleton, CarrySettings(numerics=num), exclude_seeds=("carry__80N_1.2",))
    m = evaluate_phase(out, np.linspace(0.0, out.result.duration, 1001))
    assert max_root_residual(m) <= 0.01 * _weight(skeleton)


def test_summary_reports_the_largest_root_residual(dense, delivery, skeleton):
    info = summary(skeleton, "deliver", DeliverySettings().as_dict(), dense, delivery.summary())
    assert info["max_root_residual_N"] == pytest.approx(max_root_residual(dense))
    assert info["output_rate_Hz"] == pytest.approx(OUTPUT_RATE)
    assert set(info["max_root_residual_N_per_phase"]) == set(dense.phases)



def test_contact_forces_are_continuous_at_touch_down_and_lift_off(skeleton):
    """The carrying step's landing foot takes its load from zero, the trailing foot leaves
    the floor at zero, and the vertical GRF has no jump: it changes by less than 5 % of the
    weight between rows 1 ms apart (at most 2.4 % here; before, the landing foot took 492 N
    at its first sample)."""
    out = solve_carry(skeleton, CarrySettings())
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
