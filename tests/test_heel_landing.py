"""The carrying step landing on the heel (CarrySettings.landing = 'heel'): the foot touches
down toes up and rolls down about its heel to flat (tasks.gait: heel mode)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from deliversim.dynamics.functions import CONTACT_KEYS
from deliversim.tasks.carry import HEEL_ROCKER_END, CarrySettings, solve_carry
from deliversim.tasks.dense import evaluate_phase
from deliversim.tasks.gait import HEEL_PAD
from deliversim.viz.gait_cycle import stride


@pytest.fixture(scope="module")
def flat(skeleton):
    return solve_carry(skeleton, CarrySettings.for_model("thesis"))


@pytest.fixture(scope="module")
def heel(skeleton):
    return solve_carry(skeleton, CarrySettings.for_model("thesis", landing="heel"))


def test_the_heel_landing_converges(heel):
    assert heel.result.success and heel.result.max_violation <= 1e-6


def test_the_heel_rests_and_alone_carries_the_foot_while_the_foot_rolls_down(heel):
    T = heel.result.duration
    t = np.linspace(0.0, HEEL_ROCKER_END * T, 401)  # between the samples and check points too
    m = evaluate_phase(heel, t)
    pts = m.points()
    rest = pts["heel_r"][-1]  # where the heel lies once the foot is flat
    drift = np.abs(pts["heel_r"] - rest).max(axis=0)
    assert drift[0] <= HEEL_PAD + 5e-4 and drift[1] <= HEEL_PAD + 5e-4, drift
    foot = pts["toe_r"][-1, 0] - rest[0]  # heel to toe (m)
    assert pts["toe_r"][0, 1] > foot * np.sin(np.radians(10.0))  # toes up by more than 10 deg at touch-down
    assert np.all(np.diff(pts["toe_r"][:, 1]) <= 1e-6)  # the foot rolls down, never back up
    loaded = m.f_contact[1:-1]  # the rocker's inside (the flat foot's ball and toe load from its end on)
    for k, (side, name) in enumerate(CONTACT_KEYS):
        if side == "r" and name != "heel":
            assert np.all(loaded[:, 2 * k : 2 * k + 2] == 0.0), name
    assert loaded[:, 2 * CONTACT_KEYS.index(("r", "heel")) + 1].max() > 0.5 * 9.81 * 80  # the heel takes the weight


def loading_knee(o) -> float:
    """The landing leg's largest knee flexion over the first 30 % of its gait cycle (deg),
    on a dense grid (between the samples too)."""
    s = stride(evaluate_phase(o, np.linspace(0.0, o.result.duration, 901)), o.result.duration)
    return float(s["knee_flexion"][s["cycle_percent"] <= 30].max())


def test_landing_on_the_heel_is_cheaper_and_less_crouched_than_flat(skeleton, flat, heel):
    """The step's objective is lower on the heel (a better optimum the flat touch-down keeps
    out of reach), and the loading knee flexes less: closer to people's 15-20 deg."""
    assert heel.result.objective < 0.9 * flat.result.objective
    assert loading_knee(heel) < loading_knee(flat) - 8.0
    assert loading_knee(heel) < 40.0


def test_lighter_rates_and_a_slower_roll_walk_with_a_straighter_knee(skeleton, heel):
    """The force- and torque-rate terms price the loading itself (docs/findings/carrying.md,
    "The smoothing terms and the heel rocker"): lighter rates and a roll-down to 0.3 of the
    step take the loading knee from ~36 to ~26 deg at 80 N, 1.2 m/s, with a double-hump
    vertical GRF within 1.3 body-plus-box weights, as in people."""
    num = replace(CarrySettings.for_model("thesis").numerics, force_rate=1e-4, torque_rate=1e-4)
    human = solve_carry(skeleton, CarrySettings.for_model("thesis", landing="heel", rocker_end=0.3, numerics=num))
    assert human.result.success and human.result.max_violation <= 1e-6
    assert loading_knee(human) < loading_knee(heel) - 6.0
    assert loading_knee(human) < 28.0
    s = stride(evaluate_phase(human, np.linspace(0.0, human.result.duration, 901)), human.result.duration)
    vgrf = s["vgrf"][s["cycle_percent"] <= 60]
    assert vgrf.max() < 1.3
    early, late = vgrf[: len(vgrf) // 2], vgrf[len(vgrf) // 2 :]
    trough = vgrf[np.argmax(early): len(early) + np.argmax(late)].min()
    assert trough < 0.85 * min(early.max(), late.max())  # two humps, a trough between
