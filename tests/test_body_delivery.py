"""Slow: the whole delivery for the ends of the body range (issue 19, item 5).

    .venv/bin/python -m pytest -m slow tests/test_body_delivery.py

ANSUR II's 5th-percentile woman with the task scaled to her (the thesis's h2 = 1.0 m is
above her chin: docs/body.md) and 95th-percentile man at the thesis's workplace.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from deliversim.model import anthropometry
from deliversim.model.body import BodySpec, scale_task, skeleton_for
from deliversim.tasks.deliver import PHASES, DeliverySettings, solve_delivery
from deliversim.validate.report import run_validation

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("body", [BodySpec(**anthropometry.population("female", 5), scale_task=True),
                                  BodySpec(**anthropometry.population("male", 95))], ids=str)
def test_every_phase_converges_and_the_lift_validates(body):
    skel = skeleton_for(body)
    settings = replace(scale_task(DeliverySettings.for_model("thesis"), body), leg_length=skel.standing_height)
    out = solve_delivery(skel, settings)
    assert set(out.phases) == set(PHASES)
    for name, o in out.phases.items():
        assert o.result.success and o.result.max_violation < 1e-6, (name, o.result.status)
    m = out.dense_motion()
    assert m.skeleton is skel and np.isclose(m.skeleton.total_mass, body.body_mass)
    report, _, _ = run_validation(m)
    lift = report["phases"]["lift"]["forward"]
    assert lift["upright"] and lift["tracking_rmse_deg"] < 3.0, lift["tracking_rmse_deg"]
