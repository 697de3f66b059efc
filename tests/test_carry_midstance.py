"""The carrying step joined at mid-stance (CarrySettings.join = 'mid_stance'): C2 from one
step to the next, the heel landing inside the step, a double-humped vertical force."""

from __future__ import annotations

import numpy as np
import pytest

from deliversim.cli_errors import UsageError
from deliversim.dynamics.functions import CONTACT_KEYS
from deliversim.motion.shift import MIRROR
from deliversim.tasks.carry import CarrySettings, solve_carry
from deliversim.tasks.carry_midstance import HALF, STANCE_LIFT_OFF, solve_step
from deliversim.tasks.dense import evaluate_phase

SETTINGS = CarrySettings.for_model("thesis", landing="heel", join="mid_stance")


@pytest.fixture(scope="module")
def step(skeleton):
    """From the heel-strike step's solution (its own test module solves it from the seeds)."""
    heel = solve_carry(skeleton, CarrySettings.for_model("thesis", landing="heel"))
    return solve_step(skeleton, SETTINGS, x0=heel.extra["x"])


def _weight(skel, o) -> float:
    return (skel.total_mass + o.params["box_mass"]) * skel.gravity


def test_the_mid_stance_step_converges(step):
    assert step.result.success and step.result.max_violation <= 1e-6
    assert step.extra["join"] == "mid_stance"


def test_the_step_repeats_c2_its_forces_too(skeleton, step):
    """At the join the next step (mirrored, one step on) starts where this one ends in q,
    qd and qdd, the pelvis's accelerations included (they follow from the root
    equations), and with the same contact forces: nothing jumps from step to step."""
    m = step.motion
    L = step.extra["step_length_m"]
    q_next = m.q[0][MIRROR].copy()
    q_next[0] += L
    np.testing.assert_allclose(m.q[-1], q_next, atol=1e-6)
    np.testing.assert_allclose(m.qd[-1], m.qd[0][MIRROR], atol=1e-5)
    np.testing.assert_allclose(m.qdd[-1], m.qdd[0][MIRROR], atol=1e-4)
    f0, f1 = m.f_contact[0], m.f_contact[-1]
    np.testing.assert_allclose(f1, np.concatenate([f0[6:], f0[:6]]), atol=1e-6 * _weight(skeleton, step))
    np.testing.assert_allclose(m.tau[-1], m.tau[0][MIRROR], atol=1e-2)  # N m: the torques do not jump


def test_the_heel_lands_inside_the_step_from_zero_force(skeleton, step):
    """The left foot is in the air before s = 0.5, lands on its heel there with no force
    and loads it smoothly; its ball and toe carry nothing until the foot is flat."""
    T = step.result.duration
    t = np.linspace(0.0, T, 2001)
    m = evaluate_phase(step, t)
    s = t / T
    k = {name: CONTACT_KEYS.index(("l", name)) for name in ("heel", "ball", "toe")}
    fz = {name: m.f_contact[:, 2 * i + 1] for name, i in k.items()}
    assert np.all(fz["heel"][s <= HALF] == 0.0)
    # It loads over tens of milliseconds, not in a jump: below 20 body-plus-box weights per
    # second over the first two sample intervals (~15 here).
    landing = (s > HALF) & (s < HALF + 0.05)
    rate = fz["heel"][landing].max() / (0.05 * T) / _weight(skeleton, step)
    assert rate < 20.0, rate
    assert fz["heel"][(s > HALF + 0.1) & (s < HALF + 0.2)].max() > 0.3 * _weight(skeleton, step)
    heel_z = m.points()["heel_l"][:, 1]
    assert heel_z[s < HALF - 0.1].min() > 1e-3  # swinging clear before it lands


def test_the_stance_force_is_double_humped_and_within_people_s_peaks(skeleton, step):
    """The landing leg's vertical force over its stance (this step from s = 0.5, then the
    mirrored next step until lift-off): two peaks of at most 1.4 body-plus-box weights
    (issue 15, item 4) with a trough between them below 0.9."""
    T = step.result.duration
    t = np.linspace(0.0, T, 2001)
    m = evaluate_phase(step, t)
    s = t / T
    w = _weight(skeleton, step)
    fz_l = m.f_contact[:, 7:12:2].sum(axis=1) / w
    fz_r = m.f_contact[:, 1:6:2].sum(axis=1) / w
    stance = np.concatenate([fz_l[s >= HALF], fz_r[(s > 0) & (s <= STANCE_LIFT_OFF)]])
    n1 = len(stance) // 2
    i1, i2 = int(np.argmax(stance[:n1])), n1 + int(np.argmax(stance[n1:]))
    assert stance.max() <= 1.4
    assert stance[i1:i2].min() < 0.9 and stance[i1] > 1.0 and stance[i2] > 1.0


def test_mid_stance_needs_the_heel_landing(skeleton):
    with pytest.raises(UsageError, match="carry_midstance.solve_step"):
        solve_carry(skeleton, SETTINGS)
    with pytest.raises(UsageError, match="needs landing = 'heel'"):
        CarrySettings.for_model("thesis", join="mid_stance").validate()
    with pytest.raises(UsageError, match="join = 'sideways'"):
        CarrySettings.for_model("thesis", join="sideways").validate()


@pytest.mark.parametrize("other_structures", [False, True])
def test_a_roll_down_without_seeds_starts_from_the_flat_heel_strike_step(skeleton, monkeypatch, other_structures):
    """A mid-stance step whose structure has no stored seeds (the heel rolling down over 0.3
    of the step) starts near the stored step of another structure (seeds.other_structure: the
    roll-down over 0.2) or, with none, from the flat-landing heel-strike step of the same
    inputs shifted half a step, and converges C2 at its join as the seeded one does."""
    from deliversim.tasks import seeds

    if not other_structures:
        monkeypatch.setattr(seeds, "other_structure", lambda *a, **k: None)
    o = solve_step(skeleton, CarrySettings.for_model("thesis", landing="heel", join="mid_stance", rocker_end=0.3))
    assert o.result.success and o.result.max_violation <= 1e-6
    expected = "seed carry_mid__80N_1.2 of another structure" if other_structures else "guess"
    assert o.result.start.startswith(expected), o.result.start
    m = evaluate_phase(o, np.array([0.0, o.result.duration]))
    np.testing.assert_allclose(m.qdd[-1], m.qdd[0][MIRROR], atol=1e-4)
