"""Forward replay: the twin with contacts, driven by the predicted torques plus a time-varying LQR."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
import scipy.linalg

from deliversim.dynamics.functions import CONTACT_KEYS
from deliversim.model.skeleton import ACTUATED_DOFS, DOF_NAMES, load_skeleton
from deliversim.motion.fixtures import arm_raise
from deliversim.validate import lqr
from deliversim.validate import replay_forward as rf
from deliversim.validate.metrics import forward_metrics
from deliversim.validate.twin import load_twin

# Arm raise without the trunk bend: its predicted CoP (-0.02 .. 0.075 m) stays between heel
# (-0.05) and ball (0.09) with every point force pushing, so a flat foot can carry it.
ARM_ONLY = {"shoulder": -0.9, "elbow": -0.6}


@pytest.fixture(scope="module")
def skel():
    return load_skeleton()


@pytest.fixture(scope="module")
def motion(skel):
    return arm_raise(skel, duration=1.0, amplitude=ARM_ONLY)


@pytest.fixture(scope="module")
def replay(motion):
    return rf.forward_replay(motion)


@pytest.fixture(scope="module")
def metrics(replay, motion):
    ol = rf.forward_replay(motion, feedback=0.0, gains=replay.gains, stop_when_fallen=True)
    return forward_metrics(replay, ol, motion, 0.0, motion.duration)


def _bw(skel):
    return skel.total_mass * skel.gravity


def test_consistent_motion_replays_upright_with_the_predicted_grf(replay, metrics):
    assert replay.upright and not replay.diverged and replay.end_time == pytest.approx(1.0)
    assert not replay.warnings
    for side in ("r", "l"):
        assert metrics["grf_rmse_bw"][side]["z"] < 0.01
        assert metrics["grf_rmse_bw"][side]["y"] < 0.01
    assert metrics["tracking_rmse_deg"] < 0.5
    assert metrics["feedback_share"] < 0.10
    assert metrics["cop_inside_share"] == 1.0
    assert metrics["torque_limit_exceed_share"] == 0.0


def test_no_hand_of_god(replay, skel):
    """Only the 11 joint motors act: the global DOFs carry no motor and the total floor force
    carries body and box through the motion (sum F = m a_com, here about m g)."""
    m, _ = load_twin(skel)
    driven = {DOF_NAMES[m.jnt_dofadr[m.actuator_trnid[a, 0]]] for a in range(m.nu)}
    assert driven == {DOF_NAMES[i] for i in ACTUATED_DOFS}
    total = replay.grf[:, :, 1].sum(axis=1)
    assert np.mean(total) == pytest.approx((skel.total_mass + 8.0) * skel.gravity, rel=2e-3)


def test_open_loop_falls_where_the_lqr_holds(replay, metrics):
    """Standing is an inverted pendulum: the predicted torques alone drift off within a second."""
    assert metrics["upright"]
    assert 0.2 < metrics["open_loop_upright_s"] < 1.0


def test_lqr_gains_balance_the_linearised_stance(motion, replay):
    """K (G, 11, 28) on the LQR grid; at the first sample the linearised standing body is
    unstable on its own and stable with the gain (the root DOFs included in the state)."""
    g = replay.gains
    assert g.K.shape == (len(g.time), 11, 28) and np.isfinite(g.K).all()
    np.testing.assert_allclose(np.diff(g.time), lqr.LQR_STEP_S, atol=1e-12)
    m, ids = rf.twin_for_replay(motion)
    A, B, _, agree = lqr.linearise(m, ids, motion, g.offset_m)
    assert np.abs(np.linalg.eigvals(A[0])).max() > 1.0
    assert np.abs(np.linalg.eigvals(A[0] - B[0] @ g.K[0])).max() < 1.0
    assert np.abs(g.K[0][:, :3]).max() > 0  # the root state feeds the motors
    assert agree.shape == (len(motion.time), 6)


def test_doubling_solves_the_stationary_riccati_equation_and_samples_interpolate(motion, replay):
    """The terminal cost by doubling is scipy's DARE solution; the linearisation at every
    second sample is exact there and linear in time between."""
    m, ids = rf.twin_for_replay(motion)
    A, B, Q, _ = lqr.linearise(m, ids, motion, replay.gains.offset_m)
    R = np.diag(np.abs(m.actuator_ctrlrange).max(axis=1) ** -2.0)
    P = lqr.stationary_cost(A[-1], B[-1], Q[-1], R)
    P_scipy = scipy.linalg.solve_discrete_are(A[-1], B[-1], Q[-1], R)
    assert np.abs(P - P_scipy).max() < 1e-7 * np.abs(P_scipy).max()
    li = lqr.linearised_samples(len(motion.time))
    assert len(li) < len(motion.time) and li[-1] == len(motion.time) - 1
    A1, _, _, _ = lqr.linearise(m, ids, motion, replay.gains.offset_m, stride=1)
    np.testing.assert_allclose(A[li], A1[li], rtol=0, atol=1e-12)
    mid = li[1] - 1  # halfway between two linearised samples (the fixture's time steps are even)
    np.testing.assert_allclose(A[mid], 0.5 * (A1[li[0]] + A1[li[1]]), rtol=0, atol=1e-12)


def test_contact_offset_carries_the_first_sample(motion, skel):
    """At the offset MuJoCo's soft contacts carry the static first sample: no vertical root force;
    half a millimetre higher they carry visibly less."""
    m, ids = rf.twin_for_replay(motion)
    off = lqr.penetration_offset(m, ids, motion)
    assert 0.0 < off < 0.005
    root = lqr.root_residual(m, ids, motion, off)
    assert abs(root[0, 1]) < 1e-6 * _bw(skel)
    assert lqr.root_residual(m, ids, motion, off - 5e-4)[0, 1] > 0.05 * _bw(skel)


def test_feedback_scale_zero_is_open_loop(motion, replay):
    ol = rf.forward_replay(motion, feedback=0.0, gains=replay.gains, stop_when_fallen=True)
    assert np.abs(ol.feedback).max() < 1e-9
    assert not ol.upright


def test_cop_and_grf_from_cfrc_ext_equal_mj_contact_force(replay, skel):
    m, ids = load_twin(skel)
    m.opt.integrator = rf.INTEGRATOR
    d = mujoco.MjData(m)
    k = len(replay.time) // 2
    d.qpos[:], d.qvel[:] = replay.q[k], replay.qd[k]
    mujoco.mj_forward(m, d)
    mujoco.mj_rnePostConstraint(m, d)
    f6, force, num, den = np.zeros(6), np.zeros((2, 3)), np.zeros(2), np.zeros(2)
    for i in range(d.ncon):
        c = d.contact[i]
        mujoco.mj_contactForce(m, d, i, f6)
        foot = ids.geom_foot[int(c.geom2)]  # the floor is geom1 (normal points into the sphere)
        force[foot] += c.frame.reshape(3, 3).T @ f6[:3]
        num[foot] += f6[0] * c.pos[1]
        den[foot] += f6[0]
    feet = rf._foot_bodies(m, ids)
    grf, cop = rf._foot_loads(d.cfrc_ext[[b for f in feet for b in f]][None], d.subtree_com[1][None],
                              [len(f) for f in feet], 1.0)
    np.testing.assert_allclose(grf[0], force[:, 1:], atol=1e-8)
    np.testing.assert_allclose(cop[0], num / den, atol=1e-5)  # contact points sit 0.2 mm below z = 0


def _rms(x, axis=None):
    return np.sqrt(np.mean(np.square(x), axis=axis))


def test_one_millisecond_is_converged(motion, replay):
    """The 1 ms replay against one at 0.25 ms (with the gains of the 0.25 ms model): the same
    floor forces, and the same tracking of every joint but the toes. The prediction leaves
    the toes touching but unloaded, a marginal contact: MuJoCo lifts the light toes off by
    a fraction of a millimetre (1 ms) to 3 mm (0.25 ms), so their angle (0.3 against 1.1 deg
    RMS) depends on the step while no force does (the GRF assertions below)."""
    fine = rf.forward_replay(motion, timestep=0.00025)
    bw = _bw(motion.skeleton)
    a = forward_metrics(replay, None, motion, 0.0, 1.0)
    b = forward_metrics(fine, None, motion, 0.0, 1.0)
    for side in ("r", "l"):
        for axis in ("y", "z"):
            assert abs(a["grf_rmse_bw"][side][axis] - b["grf_rmse_bw"][side][axis]) < 1e-3
    assert np.abs(replay.grf[::4] - fine.grf[::16][: len(replay.grf[::4])]).max() < 0.01 * bw
    toes = [k for k, key in enumerate(CONTACT_KEYS) if key[1] == "toe"]
    assert (motion.f_contact[:, 1::2][:, toes] < 0.01 * bw).all()  # the toes carry nothing
    body = [n for n in a["tracking_rmse_deg_per_joint"] if not n.startswith("mtp")]
    track = [_rms([m["tracking_rmse_deg_per_joint"][n] for n in body]) for m in (a, b)]
    assert abs(track[0] - track[1]) < 0.01  # 0.061 against 0.064 deg


def test_checker_flags_scaled_torques(motion, replay, metrics):
    """With 80 % of the torques the feedback must supply the missing fifth: its share of the
    total torque jumps to about 0.2, and the motors apply the full torque of the unscaled
    replay (to 2.2 % RMS) along the same motion (0.15 deg RMS): the stiff LQR carries the
    deficit with little lag, so the share, not the tracking, flags it."""
    tau = motion.tau.copy()
    tau[:, 3:] *= 0.8
    bad = dataclasses.replace(motion, tau=tau)
    fw = rf.forward_replay(bad)
    m = forward_metrics(fw, None, bad, 0.0, bad.duration)
    assert m["feedback_share"] == pytest.approx(0.2, abs=0.03)
    assert m["feedback_share"] > 4 * metrics["feedback_share"]
    assert _rms(fw.tau - replay.tau) < 0.03 * _rms(replay.tau)
    assert np.degrees(_rms(fw.q[:, 3:] - replay.q[:, 3:])) < 0.2


def test_checker_flags_wrong_box_mass(motion):
    """Claiming a 12 kg box for torques and forces balanced with 8 kg: MuJoCo carries the real
    12 kg, so each foot pushes about 2 kg g more than predicted."""
    bad = dataclasses.replace(motion, box_mass=np.full(len(motion.time), 12.0))
    fw = rf.forward_replay(bad)
    extra = np.mean(fw.grf[:, :, 1] - fw.grf_pred[:, :, 1], axis=0)
    np.testing.assert_allclose(extra, 2.0 * motion.skeleton.gravity, rtol=0.1)
    m = forward_metrics(fw, None, bad, 0.0, bad.duration)
    assert m["grf_rmse_bw"]["r"]["z"] > 0.02
