"""The carrying step landing on the heel (CarrySettings.landing = 'heel'): the foot touches
down toes up and rolls down about its heel to flat (tasks.gait: heel mode)."""

from __future__ import annotations

import numpy as np
import pytest

from deliversim.dynamics.functions import CONTACT_KEYS
from deliversim.tasks.carry import HEEL_ROCKER_END, CarrySettings, solve_carry
from deliversim.tasks.dense import evaluate_phase
from deliversim.tasks.gait import HEEL_PAD
from deliversim.viz.gait_cycle import stride


@pytest.fixture(scope="module")
def flat(skeleton):
    return solve_carry(skeleton, CarrySettings())


@pytest.fixture(scope="module")
def heel(skeleton):
    return solve_carry(skeleton, CarrySettings(landing="heel"))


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


def test_landing_on_the_heel_is_cheaper_and_less_crouched_than_flat(skeleton, flat, heel):
    """The step's objective is lower on the heel (a better optimum the flat touch-down keeps
    out of reach), and the loading knee flexes less: closer to people's 15-20 deg."""
    assert heel.result.objective < 0.9 * flat.result.objective

    def loading_knee(o):
        s = stride(evaluate_phase(o, np.linspace(0.0, o.result.duration, 901)), o.result.duration)
        return s["knee_flexion"][s["cycle_percent"] <= 30].max()

    assert loading_knee(heel) < loading_knee(flat) - 8.0
    assert loading_knee(heel) < 40.0
