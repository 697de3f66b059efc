"""The delivery joined at mid-stance (DeliverySettings.for_model("thesis", landing='heel', join='mid_stance')):
every join C2 (issue 15, item 3); its dense output, torque shares and spine headline
(item 6) are checked with the default delivery's in tests/test_dense.py."""

from __future__ import annotations

import numpy as np
import pytest

from deliversim import cli
from deliversim.ergonomics.summary import ergonomic_summary, spine_stats
from deliversim.tasks.coordinates import foot_space_of
from deliversim.tasks.deliver import PHASES, DeliverySettings, solve_delivery
from deliversim.tasks.dense import evaluate_phase, uniform_times
from deliversim.tasks.transition import (
    BRAKING_STEP_BOUNDS,
    START_MID_INTERVALS,
    START_MID_LEFT,
    STOP_MID_INTERVALS,
    STOP_MID_RIGHT,
)

SETTINGS = DeliverySettings.for_model("thesis", landing="heel", join="mid_stance")


@pytest.fixture(scope="module")
def mid_delivery(skeleton):
    return solve_delivery(skeleton, SETTINGS)


def test_every_phase_converges_on_the_mid_stance_kinds(mid_delivery):
    assert list(mid_delivery.phases) == list(PHASES)
    for name, o in mid_delivery.phases.items():
        assert o.result.success and o.result.max_violation <= 1e-6, (name, o.result.status)
    kinds = [mid_delivery.phases[p].seed_kind for p in PHASES]
    assert kinds == ["lift_still", "transition_start_mid", "carry_mid", "transition_stop_mid", "lift_from_still"]


def test_every_join_is_c2(mid_delivery):
    """q, qd, qdd within 1e-6 and the contact forces within 1e-6 body-plus-box weights at all
    five joins (item 3 asks 1e-6 and 1 %), so the torques do not jump either."""
    b = mid_delivery.boundaries
    assert [(x["from"], x["to"]) for x in b] == [("lift", "transition_1"), ("transition_1", "carry"),
                                                 ("carry", "carry"), ("carry", "transition_2"),
                                                 ("transition_2", "unload")]
    for x in b:
        assert x["q"] <= 1e-6 and x["qd"] <= 1e-6 and x["qdd"] <= 1e-6, x
        assert x["force_bw"] <= 1e-6 and x["tau"] <= 1e-3, x  # weights, N m


def test_the_dense_output_runs_on_through_the_joins(mid_delivery):
    """At 1 kHz across each join the torques and forces change no more from one row to the
    next than inside the phases around it: nothing happens between the samples there."""
    m = mid_delivery.dense_motion(1000.0)
    k = np.flatnonzero(m.phase[1:] != m.phase[:-1])  # the row before each change of phase
    assert len(k) == 4  # the step -> step join keeps the name 'carry'
    dtau = np.abs(np.diff(m.tau[:, 3:], axis=0)).max(axis=1)
    df = np.abs(np.diff(m.f_contact, axis=0)).max(axis=1)
    for i in k:
        around = slice(max(i - 40, 0), i + 40)
        assert dtau[i] <= dtau[around].max() + 1e-9 and dtau[i] <= 5.0, (m.time[i], dtau[i])  # N m per ms
        assert df[i] <= 30.0, (m.time[i], df[i])  # N per ms


def test_the_stop_brakes_on_a_step_and_ends_still_with_both_feet_down(mid_delivery, skeleton):
    stop = mid_delivery.phases["transition_2"]
    lo, hi = BRAKING_STEP_BOUNDS
    assert lo <= stop.extra["braking_step"] <= hi
    m = stop.motion
    assert np.abs(m.qd[-1]).max() <= 1e-6 and np.abs(m.qdd[-1]).max() <= 1e-6
    w = (skeleton.total_mass + m.box_mass[-1]) * skeleton.gravity
    fz = m.f_contact[-1, 1::2]
    assert fz[:3].sum() > 0.1 * w and fz[3:].sum() > 0.1 * w  # both feet carry the body at the end
    # still (qd = qdd = 0): the floor carries the body and the box exactly, and nothing pushes
    assert fz.sum() == pytest.approx(w, rel=1e-6)
    assert abs(m.f_contact[-1, 0::2].sum()) <= 1e-6 * w
    # the right sets down with no force and loads from there (continuous forces)
    lift, down = (round(STOP_MID_RIGHT[k][0] / STOP_MID_INTERVALS * (len(m.time) - 1)) for k in (2, 3))
    right = m.f_contact[:, 1:6:2].sum(axis=1)
    assert np.all(right[lift : down + 1] <= 1e-6) and right[down + 4] > 1.0  # N: loading


def test_the_start_lifts_its_first_foot_heel_first_and_softly(mid_delivery, skeleton):
    """Gait initiation: the heel of the first swing foot rises before its toes leave (a
    pivot on the ball), and the stance foot's vertical force stays below 1.4 body-plus-box
    weights (lifted off flat, the foot was snatched up: 1.6)."""
    start = mid_delivery.phases["transition_1"]
    m = evaluate_phase(start, uniform_times(start.result.duration, 1000.0))
    w = (skeleton.total_mass + m.box_mass[0]) * skeleton.gravity
    fz = m.f_contact[:, 1::2]
    assert fz[:, :3].sum(axis=1).max() < 1.4 * w and fz[:, 3:].sum(axis=1).max() < 1.4 * w
    assert spine_stats(m)["peak_abs_Nm"] < 150.0  # N m; the lift's is 210
    heel_off, lift_off = (START_MID_LEFT[1][k] / START_MID_INTERVALS for k in (0, 1))
    t = start.result.duration * np.array([lift_off - 1e-3, heel_off - 0.02])
    u = np.array([foot_space_of(skeleton, q)[0] for q in evaluate_phase(start, t).q])
    assert u[0, 12] > np.radians(5) and abs(u[0, 11]) <= 1e-9  # on its ball, the heel up
    assert abs(u[1, 12]) <= 1e-9  # flat before heel-off


def test_a_mid_stance_join_without_heel_landings_is_refused(tmp_path, capsys):
    """The flat landing inside a step is not built: a clear one-line error, exit 2, nothing
    written; the TOML key is checked the same way."""
    out = tmp_path / "run"
    assert cli.main(["deliver", "--model", "thesis", "--join", "mid_stance", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "join = 'mid_stance' needs landing = 'heel'" in err[0]
    assert not out.exists()
    f = tmp_path / "task.toml"
    f.write_text('[deliver]\njoin = "midstance"\nlanding = "heel"\n')
    assert cli.main(["deliver", "--config", str(f), "--out", str(out)]) == 2
    assert "join = 'midstance' is not one of" in capsys.readouterr().err
    assert not out.exists()


def test_the_heavy_case_joins_c2_from_its_seeds_too(skeleton):
    """160 N at 1.2 m/s (a seed of the grid, scripts/make_seeds.py --mid): every join C2,
    no joint at its limit, each phase from its own seed."""
    settings = DeliverySettings.for_model("thesis", weight=160.0, landing="heel", join="mid_stance")
    out = solve_delivery(skeleton, settings)
    for x in out.boundaries:
        assert x["qdd"] <= 1e-6 and x["force_bw"] <= 1e-6, x
    assert all(o.result.start.startswith(("seed ", "blend")) for o in out.phases.values())
    assert ergonomic_summary(out.dense_motion())["headline"]["at_limit"] == {}



def _params(skeleton, delivery, kind):
    """The parameters of transition kind ('start_mid', 'stop_mid') in the delivery."""
    from dataclasses import replace

    from deliversim.tasks import deliver_mid
    from deliversim.tasks.deliver import _carry_frame_shift, start_params

    lift, mid = delivery.phases["lift"], delivery.phases["carry"]
    if kind == "stop_mid":
        return deliver_mid.stop_mid_params(mid, SETTINGS.weight / skeleton.gravity)
    heel = replace(SETTINGS, join="heel_strike")
    shift = _carry_frame_shift(skeleton, mid, 0)
    return deliver_mid.start_mid_params(start_params(skeleton, heel, lift, mid), mid, shift)


def _cold_guess(skeleton, delivery, kind, pb):
    """Transition kind's cold guess (deliver_mid.start_mid_guess, stop_mid_guess) on pb,
    from the delivery's solved lift and step."""
    from deliversim.tasks import deliver_mid

    lift, mid = delivery.phases["lift"], delivery.phases["carry"]
    if kind == "stop_mid":
        return deliver_mid.stop_mid_guess(skeleton, pb, mid, foot_space_of(skeleton, lift.motion.q[-1])[0])
    return deliver_mid.start_mid_guess(skeleton, pb, mid, _params(skeleton, delivery, kind))


def _fine(skeleton, kind):
    from deliversim.tasks.transition import transition_numerics, transition_problem

    return transition_problem(skeleton, transition_numerics(kind), kind)


def test_the_cold_guesses_start_and_end_in_the_joins_states(mid_delivery, skeleton):
    """Without seeds the transitions start from kinematic guesses built on the solved step:
    the start's guess begins at the lift's rest and ends in the step's first state (its
    first step FIRST_STEP_GUESS), the stop's begins in the step's first state and ends with
    the feet together; both keep the stance feet on the floor."""
    from deliversim.motion.bspline import basis
    from deliversim.tasks.transition import FIRST_STEP_GUESS

    s = np.linspace(0.0, 1.0, 201)
    pb1, pb2 = _fine(skeleton, "start_mid"), _fine(skeleton, "stop_mid")
    p1, p2 = _params(skeleton, mid_delivery, "start_mid"), _params(skeleton, mid_delivery, "stop_mid")
    C1 = pb1.layout.unpack(_cold_guess(skeleton, mid_delivery, "start_mid", pb1))["C"]
    C2 = pb2.layout.unpack(_cold_guess(skeleton, mid_delivery, "stop_mid", pb2))["C"]
    u1, u2 = basis(pb1.layout.n_ctrl, s)[0] @ C1, basis(pb2.layout.n_ctrl, s)[0] @ C2
    end1 = np.array(p1["u1"], float)
    end1[[0, 6, 10]] += FIRST_STEP_GUESS * p1["step_length"]
    np.testing.assert_allclose(u1[0], p1["u0"], atol=2e-3)
    np.testing.assert_allclose(u1[-1], end1, atol=2e-3)
    np.testing.assert_allclose(u2[0], p2["u0"], atol=2e-3)
    assert abs(u2[-1][6] - u2[-1][10]) < 2e-3  # the feet together
    # The left ball on the floor over the start's first six knot intervals (its heel rises
    # in the guess already), the right foot flat over the stop's first two.
    assert np.abs(u1[s <= START_MID_LEFT[0][1] / START_MID_INTERVALS][:, 11]).max() < 5e-3
    assert np.abs(u2[s <= STOP_MID_RIGHT[0][1] / STOP_MID_INTERVALS][:, 7:9]).max() < 5e-3


@pytest.mark.slow
@pytest.mark.parametrize(("kind", "phase"), [("start_mid", "transition_1"), ("stop_mid", "transition_2")])
def test_the_transitions_converge_cold_to_the_seeded_optimum(mid_delivery, skeleton, kind, phase):
    """From the cold guess, solved on the coarse grid through the balance continuation
    first (deliver._coarse_balanced, as with DELIVERSIM_SEEDS=0), each transition reaches
    the optimum the delivery found from its seeds (about 110 and 80 s here)."""
    from deliversim.tasks.deliver import _coarse_balanced

    pb, params = _fine(skeleton, kind), _params(skeleton, mid_delivery, kind)
    guess, _ = _coarse_balanced(skeleton, kind, pb, params, lambda p: _cold_guess(skeleton, mid_delivery, kind, p))
    g = guess()
    r = pb.solve(params, g.x, near=g.near)
    assert r.success, r.status
    # (the delivery from its seeds stops up to 3.5e-6 above: IPOPT's tolerance is on the KKT error)
    assert r.objective == pytest.approx(mid_delivery.phases[phase].result.objective, rel=1e-5)
