"""The push-off rolling off the toes' tip (CarrySettings.toe_roll, tasks.gait: tip mode)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from deliversim.cli_errors import UsageError
from deliversim.dynamics.functions import CONTACT_KEYS
from deliversim.tasks.carry import TOE_OFF, CarrySettings, carry_numerics, solve_carry
from deliversim.tasks.dense import evaluate_phase
from deliversim.tasks.gait import HEEL_PAD
from deliversim.tasks.gait_measures import gait_table

ROLL = 0.1


def test_the_toe_roll_is_checked():
    CarrySettings.for_model("thesis", toe_roll=ROLL).validate()
    for bad in (0.15, TOE_OFF, -0.1):
        with pytest.raises(UsageError, match="toe_roll"):
            CarrySettings.for_model("thesis", toe_roll=bad).validate()
    CarrySettings.for_model("thesis", landing="heel", join="mid_stance", toe_roll=ROLL).validate()
    # From mid-stance the roll may span the double support (from the other heel's landing).
    CarrySettings.for_model("thesis", landing="heel", join="mid_stance", toe_roll=TOE_OFF).validate()
    for bad in (0.3, 0.15):
        with pytest.raises(UsageError, match="toe_roll"):
            CarrySettings.for_model("thesis", landing="heel", join="mid_stance", toe_roll=bad).validate()


def human_settings(**kw) -> CarrySettings:
    """The most human step found (docs/findings/carrying.md, "Rolling off the toes"):
    heel landing, roll-down to 0.3, light rates, passive moments, joint accelerations,
    the Achilles tendon, and the push-off's roll off the toes; kw: other fields."""
    num = replace(carry_numerics(), force_rate=1e-4, torque_rate=1e-4, passive_moments=True,
                  joint_acceleration=0.01, ankle_tendon=600.0)
    return CarrySettings.for_model("thesis", landing="heel", rocker_end=0.3, toe_roll=ROLL, numerics=num, **kw)


@pytest.fixture(scope="module")
def human(skeleton):
    return solve_carry(skeleton, human_settings())


def test_the_trailing_foot_rolls_about_its_resting_toe_tip_and_only_the_tip_is_loaded(human):
    r = human.result
    assert r.success and r.max_violation <= 1e-6
    T = r.duration
    t = np.linspace((TOE_OFF - ROLL) * T, TOE_OFF * T, 201)  # between the samples and check points too
    m = evaluate_phase(human, t)
    pts = m.points()
    rest = pts["toe_l"][0]
    drift = np.abs(pts["toe_l"] - rest).max(axis=0)
    assert drift[0] <= HEEL_PAD + 5e-4 and drift[1] <= HEEL_PAD + 5e-4, drift
    assert pts["ball_l"][-1, 1] > 2 * HEEL_PAD  # the toes pitch up: the ball is off the floor by toe-off
    assert np.all(np.diff(pts["ball_l"][:, 1]) >= -1e-6)  # and rises all along the roll
    for k, (side, name) in enumerate(CONTACT_KEYS):
        if side == "l" and name != "toe":
            assert np.all(m.f_contact[1:-1, 2 * k : 2 * k + 2] == 0.0), name
    assert m.f_contact[1:-1, 2 * CONTACT_KEYS.index(("l", "toe")) + 1].max() > 50.0  # the tip pushes off


def test_rolling_off_the_toes_walks_within_normal_walking_at_the_thesis_defaults(skeleton, human):
    """Issue 15, item 4 at 80 N, 1.2 m/s, on the dense output: loading knee <= 25 deg, swing
    knee 55-70, hip range <= 50; knee, hip and ankle speeds <= 8, 5, 7 rad/s; a double-humped
    vertical GRF of at most 1.4 body-plus-box weights."""
    t = gait_table(skeleton, human)
    assert t["stance knee"] <= 25.0
    assert 55.0 <= t["swing knee"] <= 70.0
    assert t["hip range"] <= 50.0
    assert t["knee rad/s"] <= 8.0 and t["hip rad/s"] <= 5.0 and t["ankle rad/s"] <= 7.0
    assert max(t["GRF peak 1"], t["GRF peak 2"]) <= 1.4
    assert t["GRF extrema"] == 3 and t["GRF trough"] < min(t["GRF peak 1"], t["GRF peak 2"]) - 0.1


def test_the_pelvis_tilt_bound_is_checked():
    CarrySettings.for_model("thesis", pelvis_tilt=5.0).validate()
    for bad in (0.5, 31.0):
        with pytest.raises(UsageError, match="pelvis tilt"):
            CarrySettings.for_model("thesis", pelvis_tilt=bad).validate()


def test_the_pelvis_held_near_upright_costs_almost_nothing_and_flexes_the_hips(skeleton, human):
    """The step's pelvis leans back at its optimum (a flat direction of the objective: the
    thighs' absolute angles are people's either way); bounded at 5 deg it stays within the
    bound, costs less than 2 % more, and the hips' angles move towards people's flexion."""
    upright = solve_carry(skeleton, human_settings(pelvis_tilt=5.0), x0=human.extra["x"])  # from the free optimum
    r, free = upright.result, human.result
    assert r.success and r.max_violation <= 1e-6
    assert np.abs(np.degrees(r.q[:, 2])).max() <= 5.0 + 1e-6
    assert np.abs(np.degrees(free.q[:, 2])).max() > 5.0  # the bound acts
    assert r.objective <= 1.02 * free.objective
    hips = [6, 10]
    assert np.degrees(-r.q[:, hips]).max() >= np.degrees(-free.q[:, hips]).max() + 5.0  # more hip flexion


def test_the_mid_stance_step_rolls_off_the_toes_too(skeleton):
    """The C2 step (join = 'mid_stance'): its trailing (right) foot rolls about its resting
    toe tip over the last ROLL of its stance, only the tip loaded."""
    from deliversim.tasks.carry_midstance import STANCE_LIFT_OFF, solve_step

    o = solve_step(skeleton, CarrySettings.for_model("thesis", landing="heel", join="mid_stance", toe_roll=ROLL))
    r = o.result
    assert r.success and r.max_violation <= 1e-6
    t = np.linspace((STANCE_LIFT_OFF - ROLL) * r.duration, STANCE_LIFT_OFF * r.duration, 201)
    m = evaluate_phase(o, t)
    pts = m.points()
    drift = np.abs(pts["toe_r"] - pts["toe_r"][0]).max(axis=0)
    assert drift[0] <= HEEL_PAD + 5e-4 and drift[1] <= HEEL_PAD + 5e-4, drift
    assert pts["ball_r"][-1, 1] > 2 * HEEL_PAD
    for k, (side, name) in enumerate(CONTACT_KEYS):
        if side == "r" and name != "toe":
            assert np.all(m.f_contact[1:-1, 2 * k : 2 * k + 2] == 0.0), name
