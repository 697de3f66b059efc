"""Ergonomic summary of real predicted motions: one lift, and a lift stitched to an unload.

The unload is the lift played backwards (q reversed, qd negated): inverse dynamics is even
in qd, so the reversed torques and contact forces are exactly its dynamics, and the two
phases join at the top. Every number is checked against an independent computation with
numpy on the Motion's arrays and against the NIOSH equation by hand.
"""

from __future__ import annotations

import numpy as np
import pytest

from deliversim.ergonomics import NioshTask, ergonomic_summary
from deliversim.ergonomics.summary import segments
from deliversim.model.skeleton import ACTUATED_DOFS, DOF_NAMES
from deliversim.motion.motion import Motion, concatenate
from deliversim.tasks.lift import solve_lift
from deliversim.tasks.settings import LiftSettings

SPINE = DOF_NAMES.index("spine")


@pytest.fixture(scope="module")
def lift(skeleton):
    return solve_lift(skeleton, LiftSettings()).motion  # thesis baseline: 80 N, 1 s


def reversed_phase(m: Motion, name: str) -> Motion:
    r = slice(None, None, -1)
    return Motion(m.skeleton, m.time[-1] - m.time[r], m.q[r], -m.qd[r], m.qdd[r], m.tau[r], m.f_contact[r],
                  m.box_mass[r], np.array([name] * len(m.time)))


@pytest.fixture(scope="module")
def lift_unload(lift):
    return concatenate([lift, reversed_phase(lift, "unload")])


def test_joint_shares_and_rms_match_numpy(lift):
    e = ergonomic_summary(lift)
    skel = lift.skeleton
    t = lift.time
    assert set(e["joints"]) == {DOF_NAMES[j] for j in ACTUATED_DOFS}
    for j in ACTUATED_DOFS:
        tau = lift.tau[:, j]
        share = np.where(tau >= 0, tau / skel.tau_upper[j], tau / skel.tau_lower[j])
        s = e["joints"][DOF_NAMES[j]]
        assert s["peak_share"] == pytest.approx(share.max(), rel=1e-12)
        assert abs(s["peak_Nm"]) == pytest.approx(np.abs(tau).max(), rel=1e-12)
        T = t[-1] - t[0]
        assert s["rms_Nm"] == pytest.approx(np.sqrt(np.trapezoid(tau**2, t) / T), rel=1e-12)
        assert s["rms_share"] == pytest.approx(np.sqrt(np.trapezoid(share**2, t) / T), rel=1e-12)
        assert 0 <= s["rms_share"] <= s["peak_share"]
        assert (s["limit_lower_Nm"], s["limit_upper_Nm"]) == (skel.tau_lower[j], skel.tau_upper[j])
    # A prediction respects the torque limits at its samples.
    assert e["headline"]["max_peak_share"] <= 1.0 + 1e-6
    assert any("both arms" in n for n in e["notes"])


def test_spine_moment_peak_and_integral(lift):
    e = ergonomic_summary(lift)
    m = lift.tau[:, SPINE]
    assert e["spine"]["peak_abs_Nm"] == pytest.approx(np.abs(m).max(), rel=1e-12)
    assert e["spine"]["integral_abs_Nms"] == pytest.approx(np.trapezoid(np.abs(m), lift.time), rel=1e-12)
    assert e["spine"]["integral_Nms"] == pytest.approx(np.trapezoid(m, lift.time), rel=1e-12)
    # Lifting from 30 cm the back extends: the spine moment is extensor (negative) and largest at the start.
    assert e["spine"]["peak_Nm"] < 0
    assert e["spine"]["time_of_peak_s"] < 0.3
    assert e["headline"]["spine_peak_Nm"] == e["spine"]["peak_abs_Nm"]


def test_a_heavier_torque_shows_in_the_shares(lift):
    """The summary must not saturate or ignore a torque over the limit (a checker shown to fail)."""
    over = Motion(lift.skeleton, lift.time, lift.q, lift.qd, lift.qdd, 3.0 * lift.tau, lift.f_contact,
                  lift.box_mass, lift.phase)
    a, b = ergonomic_summary(lift)["joints"], ergonomic_summary(over)["joints"]
    for j in a:
        assert b[j]["peak_share"] == pytest.approx(3.0 * a[j]["peak_share"], rel=1e-12)
    assert ergonomic_summary(over)["headline"]["max_peak_share"] > 1.0


def test_joints_at_their_limit_are_named_per_phase(lift):
    """headline.at_limit lists, per phase, each joint whose peak reaches 98 % of its limit;
    the report says which (or that none is)."""
    from deliversim.ergonomics.report_html import _at_limit
    from deliversim.ergonomics.summary import AT_LIMIT_SHARE

    shares = ergonomic_summary(lift)["joints"]
    worst = max(shares, key=lambda j: shares[j]["peak_share"])
    assert shares[worst]["peak_share"] < AT_LIMIT_SHARE  # the baseline lift stays below its limits
    assert ergonomic_summary(lift)["headline"]["at_limit"] == {}
    scale = 1.0 / shares[worst]["peak_share"]  # the worst joint exactly at its limit
    at = Motion(lift.skeleton, lift.time, lift.q, lift.qd, lift.qdd, scale * lift.tau, lift.f_contact,
                lift.box_mass, lift.phase)
    found = ergonomic_summary(at)["headline"]["at_limit"]
    assert worst in found["lift"] and found["lift"][worst] == pytest.approx(1.0, abs=1e-3)
    assert all(v >= AT_LIMIT_SHARE for v in found["lift"].values())
    assert f"{worst} 100 %" in _at_limit(found) and "no joint" in _at_limit({})


def test_niosh_from_the_motion_matches_the_settings(lift):
    """H, V at the origin and destination come from the Motion's hand and ankles."""
    e = ergonomic_summary(lift)
    (n,) = e["niosh"]
    s = LiftSettings()
    assert n["phase"] == "lift"
    assert n["h_origin_cm"] == pytest.approx(100 * s.d1, abs=1e-6)
    assert n["v_origin_cm"] == pytest.approx(100 * s.h1, abs=1e-6)
    assert n["h_destination_cm"] == pytest.approx(100 * s.d2, abs=1e-6)
    assert n["d_cm"] == pytest.approx(100 * (s.h2 - s.h1), abs=1e-6)
    load = s.weight / lift.skeleton.gravity
    assert n["load_kg"] == pytest.approx(load)
    rwl = 23 * (25 / 50) * (1 - 0.003 * 45) * (0.82 + 4.5 / 70)
    assert n["rwl_kg"] == pytest.approx(rwl, rel=1e-6)
    assert n["lifting_index"] == pytest.approx(load / rwl, rel=1e-6)
    assert n["spine"]["peak_abs_Nm"] == e["spine"]["peak_abs_Nm"]
    assert e["headline"]["lifting_index"] == n["lifting_index"]


def test_phases_partition_the_motion(lift_unload, lift):
    m = lift_unload
    segs = segments(m)
    assert [s.name for s in segs] == ["lift", "unload"]
    assert segs[1].first == segs[0].last  # the unload starts at the lift's last instant
    e = ergonomic_summary(m)
    ph = e["phases"]
    assert ph["lift"]["duration_s"] + ph["unload"]["duration_s"] == pytest.approx(m.duration)
    total = ph["lift"]["spine"]["integral_abs_Nms"] + ph["unload"]["spine"]["integral_abs_Nms"]
    assert total == pytest.approx(e["spine"]["integral_abs_Nms"], rel=1e-12)
    assert total == pytest.approx(2 * ergonomic_summary(lift)["spine"]["integral_abs_Nms"], rel=1e-12)
    for j, s in ph["unload"]["joints"].items():  # the reversed phase has the lift's peaks
        assert s["peak_share"] == pytest.approx(ph["lift"]["joints"][j]["peak_share"], rel=1e-12)


def test_niosh_for_each_lifting_phase(lift_unload):
    e = ergonomic_summary(lift_unload, NioshTask(coupling="fair"))
    lift_n, unload_n = e["niosh"]
    assert (lift_n["phase"], unload_n["phase"]) == ("lift", "unload")
    # The unload starts with the box at 100 cm, 20 cm ahead (H set to 25 cm), and lowers it 70 cm.
    assert unload_n["v_origin_cm"] == pytest.approx(100.0, abs=1e-6)
    assert unload_n["h_origin_cm"] == pytest.approx(20.0, abs=1e-6)
    load = 80.0 / 9.81
    rwl = 23 * 1.0 * (1 - 0.003 * 25) * (0.82 + 4.5 / 70) * 1.0 * 1.0  # fair coupling at V >= 75: CM = 1
    assert unload_n["rwl_kg"] == pytest.approx(rwl, rel=1e-6)
    assert unload_n["lifting_index"] == pytest.approx(load / rwl, rel=1e-6)
    assert lift_n["origin"]["CM"] == 0.95  # fair coupling below 75 cm
    assert e["headline"]["lifting_index"] == max(lift_n["lifting_index"], unload_n["lifting_index"])
    assert e["niosh_task"]["coupling"] == "fair"


def test_a_phase_that_is_not_a_lift_gets_no_niosh(lift):
    walk = Motion(lift.skeleton, lift.time, lift.q, lift.qd, lift.qdd, lift.tau, lift.f_contact, lift.box_mass,
                  np.array(["carry"] * len(lift.time)))
    e = ergonomic_summary(walk)
    assert e["niosh"] == [] and e["headline"]["lifting_index"] is None
    assert list(e["phases"]) == ["carry"]


def test_a_phase_peak_is_its_own_not_the_previous_phase_at_the_shared_instant(lift):
    """The unload's segment starts at the lift's last sample (the shared instant: integrals
    and durations run from there), but a torque there is the lift's: a spike put on that
    sample shows in the lift's peaks and not in the unload's."""
    spiked = Motion(lift.skeleton, lift.time, lift.q, lift.qd, lift.qdd, lift.tau.copy(), lift.f_contact,
                    lift.box_mass, lift.phase)
    spiked.tau[-1, SPINE] = -480.0
    e = ergonomic_summary(concatenate([spiked, reversed_phase(lift, "unload")]))
    lift_spine, unload_spine = e["phases"]["lift"]["spine"], e["phases"]["unload"]["spine"]
    assert lift_spine["peak_abs_Nm"] == pytest.approx(480.0)
    assert unload_spine["peak_abs_Nm"] == pytest.approx(np.abs(lift.tau[:, SPINE]).max(), rel=1e-12)
    assert e["phases"]["lift"]["joints"]["spine"]["peak_share"] == pytest.approx(480.0 / 500.0)
    assert e["phases"]["unload"]["joints"]["spine"]["peak_share"] < 480.0 / 500.0
    # The interval from the shared instant still counts in the unload's integral.
    seg = segments(concatenate([spiked, reversed_phase(lift, "unload")]))[1]
    assert seg.first == seg.own - 1
