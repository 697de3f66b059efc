"""The delivery with heel landings (DeliverySettings.landing = 'heel'): the carrying steps
land on the heel and roll down; the stop starts from the flat foot ('stop_flat')."""

from __future__ import annotations

import numpy as np
import pytest

from deliversim.tasks.carry import HEEL_ROCKER_END, TOE_OFF
from deliversim.tasks.deliver import PHASES, DeliverySettings, solve_delivery
from deliversim.tasks.dense import part_duration


@pytest.fixture(scope="module")
def heel_delivery(skeleton):
    return solve_delivery(skeleton, DeliverySettings.for_model("thesis", landing="heel"))


def test_every_phase_converges_and_the_stop_is_the_flat_foot_one(heel_delivery):
    assert list(heel_delivery.phases) == list(PHASES)
    for name, o in heel_delivery.phases.items():
        assert o.result.success and o.result.max_violation <= 1e-6, (name, o.result.status)
    assert heel_delivery.phases["transition_2"].seed_kind == "transition_stop_flat"
    assert heel_delivery.phases["carry"].extra["landing"] == "heel"


def test_the_stop_starts_where_the_roll_down_ends(heel_delivery, skeleton):
    """lift | start | step | step (mirrored) | the next step to s = HEEL_ROCKER_END | stop |
    unload: q and qd continuous at every join (the forces are not matched at the stop's
    start yet: reported; docs/findings/carrying.md, "The delivery on heel landings")."""
    b = heel_delivery.boundaries
    assert [(x["from"], x["to"]) for x in b] == [("lift", "transition_1"), ("transition_1", "carry"),
                                                 ("carry", "carry"), ("carry", "carry"),
                                                 ("carry", "transition_2"), ("transition_2", "unload")]
    for x in b:
        assert x["q"] <= 1e-6 and x["qd"] <= 1e-6, x
    assert b[4]["force_bw"] > 0.0 and b[3]["force_bw"] <= 1e-6  # the step join repeats its forces
    assert b[0]["qdd"] <= 1e-6 and b[0]["force_bw"] <= 1e-6, b[0]  # lift -> start is C2 here too
    carry = heel_delivery.phases["carry"]
    cut = heel_delivery.parts[4]
    assert cut[4] == HEEL_ROCKER_END and part_duration(cut) == pytest.approx(HEEL_ROCKER_END * carry.result.duration)
    # At the cut the right foot is flat on the floor and the left leaves it (the cut is its
    # toe-off, TOE_OFF = HEEL_ROCKER_END): unloaded, on or above the floor, in the air by
    # the stop's next sample.
    assert TOE_OFF == HEEL_ROCKER_END
    stop = heel_delivery.phases["transition_2"].motion
    pts = stop.points()
    for p in ("heel", "ball", "toe"):
        assert abs(pts[f"{p}_r"][0, 1]) < 2.5e-3  # within the heel pad's give
    assert np.abs(stop.grf()["l"][0]).max() < 1e-6
    assert min(pts[f"{p}_l"][0, 1] for p in ("heel", "ball", "toe")) > -1e-9
    assert min(pts[f"{p}_l"][1, 1] for p in ("heel", "ball", "toe")) > 0.0


def test_the_walk_is_one_cut_step_longer_and_the_dense_output_plays_it(heel_delivery):
    m = heel_delivery.motion
    assert np.all(np.diff(m.time) > 0) and np.abs(m.tau[:, :3]).max() < 1e-3
    L = heel_delivery.phases["carry"].extra["step_length_m"]
    first = heel_delivery.phases["transition_1"].extra["first_step"]
    walked = m.q[-1, 0] - m.q[0, 0]
    assert walked == pytest.approx((first + 1 + 2) * L, abs=0.1)
    dense = heel_delivery.dense_motion()
    assert dense.time[-1] == pytest.approx(m.time[-1], abs=1e-9)
    # The stitched samples have the cut step's end where the parts say; the dense row next
    # to it is that state moved on over the time between them, with the acceleration of
    # the side it lies on (the accelerations jump at this join: C1 only).
    t_cut = sum(part_duration(p) for p in heel_delivery.parts[:5])
    i, j = np.argmin(np.abs(dense.time - t_cut)), np.argmin(np.abs(m.time - t_cut))
    assert abs(m.time[j] - t_cut) < 1e-9
    dt = dense.time[i] - m.time[j]
    assert abs(dt) <= 0.5 / 200.0 + 1e-9
    qdd = heel_delivery.phases["transition_2"].motion.qdd[0] if dt > 0 else m.qdd[j]
    np.testing.assert_allclose(dense.q[i], m.q[j] + m.qd[j] * dt + 0.5 * qdd * dt**2, atol=1e-4)
