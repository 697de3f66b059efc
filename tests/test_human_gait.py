"""Issue 15, item 4 on the human model's carrying step rolling off the toes over its whole
double support (toe_roll = TOE_ROLL, selectable; the default rolls 0.1), at the thesis
defaults and the three other cases, on the dense output (tasks.gait_measures): the knee in
loading and swing, the hip's range, the joint speeds, a double-humped vertical GRF within 1.4
body-plus-box weights; and the pre-swing that makes them so (docs/findings/carrying.md,
"Rolling off the toes through the double support"). The steps start near the default's
seeds (seeds.other_structure)."""

from __future__ import annotations

import numpy as np
import pytest

from deliversim.model.skeleton import DOF_NAMES
from deliversim.tasks.carry_midstance import STANCE_LIFT_OFF, solve_step
from deliversim.tasks.deliver import DeliverySettings
from deliversim.tasks.dense import evaluate_phase
from deliversim.tasks.gait_measures import gait_table

CASES = [(80.0, 1.2), (80.0, 1.4), (160.0, 1.2), (80.0, 1.0)]
TOE_ROLL = 0.2


@pytest.fixture(scope="module")
def steps(skeleton):
    return {case: solve_step(skeleton, DeliverySettings(weight=case[0], speed=case[1], toe_roll=TOE_ROLL).carry())
            for case in CASES}


@pytest.mark.parametrize("case", CASES, ids=[f"{w:g}N_{v}" for w, v in CASES])
def test_the_human_step_walks_within_normal_walking(skeleton, steps, case):
    """Loading knee <= 25 deg, hip range <= 50, knee / hip / ankle <= 8 / 5 / 7 rad/s, the
    vertical GRF double-humped (three extrema, the trough 0.1 weights under both peaks)
    within 1.4 weights; the swing knee 55-70 deg in its own test (missed at 1.0 m/s)."""
    o = steps[case]
    assert o.result.success and o.result.max_violation <= 1e-6
    t = gait_table(skeleton, o)
    assert t["stance knee"] <= 25.0, t
    assert t["hip range"] <= 50.0, t
    assert t["knee rad/s"] <= 8.0 and t["hip rad/s"] <= 5.0 and t["ankle rad/s"] <= 7.0, t
    assert max(t["GRF peak 1"], t["GRF peak 2"]) <= 1.4, t
    assert t["GRF extrema"] == 3 and t["GRF trough"] < min(t["GRF peak 1"], t["GRF peak 2"]) - 0.1, t


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.xfail(
    c == (80.0, 1.0), strict=True, reason="issue 15: the 1.0 m/s swing knee reaches 51 deg")) for c in CASES],
    ids=[f"{w:g}N_{v}" for w, v in CASES])
def test_the_human_step_swings_the_knee_as_people(skeleton, steps, case):
    assert 55.0 <= gait_table(skeleton, steps[case])["swing knee"] <= 70.0


def test_the_trailing_knee_flexes_before_the_foot_leaves(skeleton, steps):
    """The pre-swing: at every case the trailing (right) knee flexes by more than 25 deg from
    the other heel's landing (s = 0.5) to its own toe-off (STANCE_LIFT_OFF) while the foot
    rolls about its toes, and leaves the floor at 30-45 deg (people 35-40; the roll over half
    the double support left it at 24.5 deg at 1.4 m/s), so that the swing starts on the floor."""
    for case, o in steps.items():
        m = evaluate_phase(o, np.array([0.5, STANCE_LIFT_OFF]) * o.result.duration)
        knee = np.degrees(m.q[:, DOF_NAMES.index("knee_r")])
        assert knee[1] - knee[0] > 25.0 and 30.0 <= knee[1] <= 45.0, (case, knee)
