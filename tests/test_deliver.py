"""The five-phase delivery: every phase converges and each starts where the last ended."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from deliversim import cli
from deliversim.jobs import summary, write_run
from deliversim.model.skeleton import DOF_NAMES
from deliversim.tasks.deliver import PHASES, DeliverySettings, solve_delivery
from deliversim.tasks.transition import FIRST_STEP_BOUNDS, START_LEFT, START_RIGHT


@pytest.fixture(scope="module")
def delivery(skeleton):
    return solve_delivery(skeleton, DeliverySettings.for_model("thesis"))


def test_every_phase_converges(delivery):
    assert list(delivery.phases) == list(PHASES)
    for name, o in delivery.phases.items():
        assert o.result.success, (name, o.result.status)
        assert o.result.max_violation <= 1e-6, name


def test_phases_join_in_position_and_velocity(delivery):
    # lift | transition_1 | carry | carry (mirrored) | transition_2 | unload
    assert len(delivery.boundaries) == 5  # six pieces: the five phases, the carry as two steps
    for b in delivery.boundaries:
        assert b["q"] <= 1e-6 and b["qd"] <= 1e-6, b
    # What else jumps there is reported (issue 15, item 3): the step join repeats the forces
    # mirrored, the walking joins do not match them yet (docs/findings/smooth_walking.md).
    step_join = delivery.boundaries[2]
    assert (step_join["from"], step_join["to"]) == ("carry", "carry")
    assert step_join["force_bw"] <= 1e-6
    lift_end = delivery.phases["lift"].motion
    start = delivery.phases["transition_1"].motion
    assert delivery.boundaries[0]["tau"] == pytest.approx(np.abs(lift_end.tau[-1, 3:] - start.tau[0, 3:]).max())
    assert all(b["qdd_dof"] in DOF_NAMES and b["tau_dof"] in DOF_NAMES[3:] for b in delivery.boundaries)


def test_the_lift_to_start_join_is_c2(delivery):
    """Issue 15, item 3: the delivery's lift ends still (qdd = 0) and the start transition
    begins still on the lift's last contact forces, so q, qd, qdd, the forces and hence the
    torques are continuous there."""
    b = delivery.boundaries[0]
    assert (b["from"], b["to"]) == ("lift", "transition_1")
    assert b["qdd"] <= 1e-6 and b["force_bw"] <= 1e-6 and b["tau"] <= 1e-3, b  # rad/s^2, weights, N m
    lift, start = delivery.phases["lift"].motion, delivery.phases["transition_1"].motion
    for m, row in ((lift, -1), (start, 0)):
        assert np.abs(m.qd[row]).max() <= 1e-6 and np.abs(m.qdd[row]).max() <= 1e-6


def test_stitched_motion_is_balanced_and_in_order(delivery, skeleton):
    m = delivery.motion
    assert m.phases == list(PHASES)
    assert np.all(np.diff(m.time) > 0)
    assert np.abs(m.tau[:, :3]).max() < 1e-3  # root residual (N, N m) at every sample of every phase
    # The person ends further along than it started, by the walked distance: the first
    # step of the gait initiation, one step to the carrying step's start, two carrying steps.
    walked = m.q[-1, 0] - m.q[0, 0]
    L = delivery.phases["carry"].extra["step_length_m"]
    first = delivery.phases["transition_1"].extra["first_step"]
    assert walked == pytest.approx((first + 1 + 2) * L, abs=0.1)


def test_gait_initiation_takes_two_steps_and_holds_the_box_in_front(delivery, skeleton):
    """The start transition: the left foot steps its first step (a design variable, within
    FIRST_STEP_BOUNDS step lengths), then the right one lands a step length past it; the
    right foot stays down until the left has landed. The
    box stays in front of the chest (shoulder flexion below 90 deg; the one-step start swung
    it to head height, shoulder at 149 deg)."""
    from deliversim.dynamics.functions import dynamics_functions
    from deliversim.dynamics.numeric import point_kinematics

    m = delivery.phases["transition_1"].motion
    L = delivery.phases["carry"].extra["step_length_m"]
    pos = point_kinematics(skeleton, m.q)[0]
    fns = dynamics_functions(skeleton)
    ball_r, ball_l = pos[:, fns.point_index("ball_r")], pos[:, fns.point_index("ball_l")]
    first = delivery.phases["transition_1"].extra["first_step"]
    assert FIRST_STEP_BOUNDS[0] - 1e-9 <= first <= FIRST_STEP_BOUNDS[1] + 1e-9
    assert ball_l[-1, 0] - ball_l[0, 0] == pytest.approx(first * L, abs=1e-6)
    assert ball_r[-1, 0] - ball_l[-1, 0] == pytest.approx(L, abs=1e-6)
    s = (m.time - m.time[0]) / (m.time[-1] - m.time[0])
    left_landed = s >= START_LEFT[1]
    right_down = s <= START_RIGHT[0]
    assert np.abs(ball_r[right_down] - ball_r[0]).max() < 1e-9
    assert np.abs(ball_l[left_landed] - ball_l[-1]).max() < 1e-9
    assert np.degrees(m.q[:, 4]).min() > -90.0


def test_the_box_rides_below_the_chin_and_clear_of_the_thighs(delivery):
    """While walking people carry a box below their line of sight: its top stays below the
    chin at every sample (a constraint) and within 5 mm of it between the samples (the 200 Hz
    output); it stays clear of the thighs and knees. In the lift and the unload the task
    puts the box (there it may pass the chin)."""
    from deliversim.tasks.clearance import box_position

    for motion, tol in ((delivery.motion, 1e-6), (delivery.dense_motion(), 0.005)):
        box = box_position(motion)
        for phase in ("transition_1", "carry", "transition_2"):
            assert box[phase]["top_below_chin_m"] >= -tol, (phase, box[phase])
            assert box[phase]["thigh_clearance_m"] >= -tol, (phase, box[phase])
            assert box[phase]["ahead_of_pelvis_m"] > 0.15  # in front of the body


def test_run_folder_has_phase_column_and_draws_each_figure_once(delivery, skeleton, tmp_path, capsys):
    m = delivery.motion
    info = summary(skeleton, "deliver", DeliverySettings.for_model("thesis").as_dict(), m, delivery.summary())
    out = write_run(tmp_path / "run", m, info)
    with open(out / "trajectory.csv") as fh:
        phases = [r["phase"] for r in csv.DictReader(fh)]
    assert list(dict.fromkeys(phases)) == list(PHASES)
    recorded = json.loads((out / "summary.json").read_text())["phases"]
    L = delivery.phases["carry"].extra["step_length_m"]
    assert recorded["transition_1"]["first_step_m"] == pytest.approx(recorded["transition_1"]["first_step"] * L)
    assert recorded["carry"]["step_length_m"] == L and "x" not in recorded["carry"]
    assert recorded["carry"]["box_position"]["top_below_chin_m"] >= -1e-6  # where the box sits, per phase
    for name in ("motion.png", "joint_angles.png", "joint_torques.png", "grf.png"):
        assert (out / "figures" / name).stat().st_size > 10_000
    assert not (out / "figures" / "phase_axis").exists()  # drawn on request only (issue 17, item 2)
    assert cli.main(["figures", str(out)]) == 0  # each phase an equal share of the axis
    for name in ("joint_angles.png", "joint_torques.png", "grf.png"):
        assert (out / "figures" / "phase_axis" / name).stat().st_size > 10_000
    assert not (out / "figures" / "phase_axis" / "motion.png").exists()  # no time axis: drawn once
    assert str(out / "figures" / "phase_axis" / "grf.png") in capsys.readouterr().out
    assert (out / "figures" / "gait_cycle.png").stat().st_size > 10_000  # against normal walking


def _check_delivery(out):
    for name, o in out.phases.items():
        assert o.result.success and o.result.max_violation <= 1e-6, (name, o.result.status)
    for b in out.boundaries:
        assert b["q"] <= 1e-6 and b["qd"] <= 1e-6, b


def test_delivery_between_the_seeds_converges_from_them(skeleton):
    """90 N at 1.1 m/s is no stored case (the grid of scripts/make_seeds.py has 80 and
    100 N): every phase is a real solve, warm-started from a blend of the seeds around it or
    from the nearest one."""
    out = solve_delivery(skeleton, DeliverySettings.for_model("thesis", weight=90.0, speed=1.1, steps=3))
    _check_delivery(out)
    assert all(o.result.start.startswith(("seed", "blend of seeds")) for o in out.phases.values())
    assert all(o.result.iterations > 0 for o in out.phases.values())
    assert out.motion.phases == list(PHASES)
    # Three steps: the last one mirrored, so the stop transition is mirrored too; feet
    # together and at rest at the end.
    assert np.abs(out.motion.qd[-1]).max() < 1e-6


def test_brisk_delivery_starts_with_a_longer_first_step(skeleton, delivery):
    """1.4 m/s, the fastest speed of the seed grid (the 80 N thesis carrying case): the start
    transition reaches it (with its first step fixed at 0.8 step lengths it had no solution
    from 1.375 m/s on), and to reach the faster gait its first step is longer than at 1.2 m/s
    (0.78 against 0.75 step lengths; 0.75 against 0.60 before the contact forces were made
    continuous at the foot events: docs/findings/smooth_walking.md)."""
    brisk = solve_delivery(skeleton, DeliverySettings.for_model("thesis", speed=1.4))
    _check_delivery(brisk)
    first_brisk = brisk.phases["transition_1"].extra["first_step"]
    first_default = delivery.phases["transition_1"].extra["first_step"]
    assert first_brisk > first_default + 0.01
    assert first_brisk < FIRST_STEP_BOUNDS[1] - 0.05  # chosen, not held at a bound


def test_phases_solved_in_parallel_give_the_sequential_answer(skeleton, monkeypatch):
    """Independent phases solve in two processes (deliversim.tasks.workers); one worker
    solves them one after the other, from the same starts, to the same motion."""
    from deliversim.tasks import threads, workers

    # a stored chain: the test is the workers, not the solves
    settings = DeliverySettings.for_model("thesis", weight=100.0, speed=1.1)
    monkeypatch.setenv(threads.ENV, "2")
    assert workers.can_fork(2)  # processes, not the threads' fallback
    parallel = solve_delivery(skeleton, settings)
    monkeypatch.setenv(threads.ENV, "1")
    sequential = solve_delivery(skeleton, settings)
    for name, o in parallel.phases.items():
        assert o.result.start == sequential.phases[name].result.start
        assert o.result.iterations == sequential.phases[name].result.iterations, name
    np.testing.assert_array_equal(parallel.motion.q, sequential.motion.q)
    np.testing.assert_array_equal(parallel.motion.tau, sequential.motion.tau)


@pytest.mark.parametrize("value", ["0", "two", "-1"])
def test_a_bad_thread_count_is_refused(skeleton, monkeypatch, value):
    from deliversim.cli_errors import UsageError
    from deliversim.tasks import threads

    monkeypatch.setenv(threads.ENV, value)
    with pytest.raises(UsageError, match="DELIVERSIM_THREADS must be a positive integer"):
        solve_delivery(skeleton, DeliverySettings.for_model("thesis"))


def test_heavy_thesis_case_delivers_with_a_larger_elbow_torque(skeleton, delivery, monkeypatch):
    """160 N (thesis section 5.3's heavy case) through all five phases, warm-started from
    lighter seeds (its own are hidden). In its carrying steps the heavier box needs a larger peak elbow torque
    (the thesis's trend; tests/test_carry.py), and over the whole delivery a larger peak
    shoulder torque. Over the whole delivery the elbow peak is larger too, but only just
    (62 against 59 N m: the 80 N start transition ends with a 59 N m elbow transient at its
    last sample, where its acceleration is free; docs/findings/transitions.md), so that is not asserted."""
    from deliversim.tasks import seeds

    shipped = seeds.library
    monkeypatch.setattr(seeds, "library", lambda phase: [s for s in shipped(phase) if "160N" not in s.name])
    heavy = solve_delivery(skeleton, DeliverySettings.for_model("thesis", weight=160.0))
    _check_delivery(heavy)
    for name in ("transition_1", "carry", "transition_2", "unload"):
        start = heavy.phases[name].result.start
        assert "seed" in start and "160N" not in start, start
    carry_heavy = heavy.phases["carry"].motion.peak_torques()
    carry_light = delivery.phases["carry"].motion.peak_torques()
    # 19.9 against 16.0 N m (the torque-rate penalty took the heel-strike jerk out of the
    # elbow: 62 against 50 before); 15 % is far beyond the solver's tolerances
    assert carry_heavy["elbow"] > 1.15 * carry_light["elbow"]
    peak_heavy, peak_light = heavy.motion.peak_torques(), delivery.motion.peak_torques()
    assert peak_heavy["shoulder"] > peak_light["shoulder"] + 5.0  # the shoulder carries the box (tests/test_carry.py)


@pytest.mark.slow
def test_delivery_without_seeds_converges(skeleton, monkeypatch):
    from deliversim.tasks import seeds

    monkeypatch.setenv(seeds.ENV_SWITCH, "0")
    out = solve_delivery(skeleton, DeliverySettings.for_model("thesis"))
    _check_delivery(out)
    assert all(o.result.start.startswith("guess") for o in out.phases.values())
    for name in ("transition_1", "transition_2"):  # first balanced by continuation (tasks.refine)
        assert "root residual relaxed" in out.phases[name].result.start


def test_a_failed_phase_in_a_worker_fails_the_delivery_naming_it(skeleton, monkeypatch):
    """The stop transition allowed one IPOPT iteration (so every start of it fails) while
    the start transition solves in the other thread: the delivery raises the stop's
    failure, after both workers have ended."""
    from dataclasses import replace

    import deliversim.tasks.deliver_mid as deliver_mid
    from deliversim.tasks.lift import SolveFailedError
    from deliversim.tasks.transition import transition_numerics

    def starved(kind, walking=None):
        num = transition_numerics(kind, walking)
        return replace(num, max_iter=1) if kind == "stop" else num

    monkeypatch.setattr(deliver_mid, "transition_numerics", starved)  # what the transitions are built from
    with pytest.raises(SolveFailedError, match="transition_2"):
        solve_delivery(skeleton, DeliverySettings.for_model("thesis", weight=90.0, speed=1.1))
