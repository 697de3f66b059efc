"""Forward replay: the MuJoCo twin with contacts (1 ms steps, ``discrete`` integrator) driven
by tau = tau_pred(t) + s K(t) (x_ref(t) - x) on the 11 motors, x = [q, qd] (28,), K (11, 28)
from ``validate.lqr``, s the feedback scale (1: the replay, 0: open loop); ctrl limits off
(excess reported). Records per 1 ms step: state, torques (N m), floor force per foot (N),
CoP (m), pelvis/head height (m), trunk pitch (rad). Settle, references, fall test and
speed: docs/findings/lqr_replay.md.
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import time as _time
from collections.abc import Iterator
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.interpolate import CubicHermiteSpline

from deliversim.dynamics.functions import CONTACT_KEYS
from deliversim.model.skeleton import ACTUATED_DOFS, SIDES
from deliversim.motion.motion import Motion
from deliversim.validate import native as _native
from deliversim.validate.lqr import LqrGains, lqr_gains
from deliversim.validate.twin import TwinIds, load_twin, set_box_mass

LOADED_FRACTION = 0.01  # of body weight: a foot carrying more is loaded (CoP defined)
SETTLE_S = 0.2  # s, standing still at the first sample to find the contact sink
FALL_HEIGHT_M = 0.15  # m, pelvis or head height band around the prediction
FALL_CHECK_S = 0.01  # s, how often stop_when_fallen tests the fall
FALL_PITCH_RAD = 0.5  # rad, trunk pitch band around the prediction (about 29 deg)
INTEGRATOR = mujoco.mjtIntegrator.mjINT_DISCRETE


@dataclass(frozen=True)
class ForwardReplay:
    """One simulation of S = n_valid recorded 1 ms steps (arrays are cut to n_valid).

    time (S,): motion clock (s). q, qd (S, 14): MuJoCo state; q_ref, qd_ref (S, 14) the
    interpolated prediction (lowered by the contact offset). tau_pred, tau (S, 11):
    predicted and applied motor torques (N m); tau - tau_pred is the feedback. grf,
    grf_pred (S, 2, 2): force of the floor on each foot [r, l] x [y, z] (N), MuJoCo's and
    the prediction's. cop (S, 2): MuJoCo's centre of pressure y per foot (m, NaN when
    unloaded); span (S, 2, 2): heel and toe y per foot (m). height, height_ref (S, 2):
    pelvis and head z (m); pitch, pitch_ref (S,) trunk pitch (rad). fall_time: motion-clock
    time of the first fallen step, or None. tau_lower, tau_upper (11,): the model's
    ctrlrange (N m). gains: the LQR; feedback_scale: s of the module docstring.
    start_offset (14,): settled start minus the lowered q0 (m, rad). diverged: MuJoCo
    reported an unstable step; warnings: MuJoCo's warning messages (captured).
    wall_s: the stepping loop (s), gains excluded (gains.wall_s).
    """

    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    tau_pred: np.ndarray
    tau: np.ndarray
    grf: np.ndarray
    grf_pred: np.ndarray
    cop: np.ndarray
    span: np.ndarray
    height: np.ndarray
    height_ref: np.ndarray
    pitch: np.ndarray
    pitch_ref: np.ndarray
    tau_lower: np.ndarray
    tau_upper: np.ndarray
    gains: LqrGains
    feedback_scale: float
    fall_time: float | None
    end_time: float
    diverged: bool
    start_offset: np.ndarray
    wall_s: float
    warnings: tuple[str, ...] = ()

    @property
    def feedback(self) -> np.ndarray:
        """(S, 11) feedback torque (N m)."""
        return self.tau - self.tau_pred

    @property
    def feedback_on(self) -> bool:
        return self.feedback_scale > 0

    @property
    def upright(self) -> bool:
        return self.fall_time is None

    def as_trace(self) -> dict:
        """The replay as the plain-dict trace of ``deliversim.viz.trace`` (for Rerun, figures),
        up to its fall (fall_time) if it fell: what the fallen body does after it says nothing
        about the prediction (the metrics leave it out too)."""
        n = len(self.time)
        if self.fall_time is not None:
            n = max(2, int(np.searchsorted(self.time, self.fall_time, side="left")))
        tau = np.zeros((n, 14))
        tau[:, 3:] = self.tau[:n]
        return {"time": self.time[:n], "qpos": self.q[:n], "tau": tau,
                "grf": {"r": self.grf[:n, 0], "l": self.grf[:n, 1]},
                "cop": {"r": self.cop[:n, 0], "l": self.cop[:n, 1]}}


def twin_for_replay(motion: Motion, timestep: float | None = None) -> tuple[mujoco.MjModel, TwinIds]:
    """The twin with the replay's integrator (and timestep, s, if given)."""
    m, ids = load_twin(motion.skeleton)
    m.opt.integrator = INTEGRATOR
    if timestep is not None:
        m.opt.timestep = timestep
    return m, ids


def _heights(m: mujoco.MjModel, ids: TwinIds, q: np.ndarray) -> np.ndarray:
    """(N, 2) pelvis and head z (m) of the twin at the poses q (N, 14) (its kinematics is the
    skeleton's, ``tests/test_mjcf_twin.py``; far cheaper here than the CasADi point map)."""
    d = mujoco.MjData(m)
    out = np.empty((len(q), 2))
    qpos, sx, kinematics = d.qpos, d.site_xpos, mujoco.mj_kinematics
    p, h = ids.pelvis_site, ids.head_site
    for qi, row in zip(q, out, strict=True):
        qpos[:] = qi
        kinematics(m, d)
        row[0], row[1] = sx[p, 2], sx[h, 2]
    return out


def _references(m: mujoco.MjModel, ids: TwinIds, motion: Motion, s: np.ndarray,
                offset: float = 0.0) -> dict[str, np.ndarray]:
    """The prediction at the simulation times s (S,), lowered by offset (m); module docstring."""
    t = motion.time

    def lin(x):
        return np.stack([np.interp(s, t, x[:, j]) for j in range(x.shape[1])], axis=1)

    grf = motion.grf()
    q = CubicHermiteSpline(t, motion.q, motion.qd)(s)
    q[:, 1] -= offset
    return {
        "q": q,
        "qd": CubicHermiteSpline(t, motion.qd, motion.qdd)(s),
        "tau": lin(motion.tau[:, list(ACTUATED_DOFS)]),
        "grf": np.stack([lin(grf[side]) for side in SIDES], axis=1),
        "height": lin(_heights(m, ids, motion.q)),
        "pitch": q[:, 2] + q[:, 3],
        "box": motion.box_mass[np.clip(np.searchsorted(t, s, side="right") - 1, 0, len(t) - 1)],
    }


def _foot_bodies(m: mujoco.MjModel, ids: TwinIds) -> list[list[int]]:
    """Per foot (SIDES order), the bodies carrying its contact spheres."""
    return [sorted({int(ids.contact_body[k]) for k, key in enumerate(CONTACT_KEYS) if key[0] == side})
            for side in SIDES]


@contextlib.contextmanager
def captured_mujoco_warnings() -> Iterator[list[str]]:
    """Collect MuJoCo's warnings in a list instead of stderr and MUJOCO_LOG.TXT."""
    messages: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)
    try:
        yield messages
    finally:
        mujoco.set_mju_user_warning(previous)


def forward_replay(motion: Motion, feedback: float = 1.0, gains: LqrGains | None = None,
                   stop_when_fallen: bool = False, timestep: float | None = None,
                   twin: tuple[mujoco.MjModel, TwinIds] | None = None, native: bool = True) -> ForwardReplay:
    """Simulate the prediction with contacts (see the module docstring).

    feedback: the scale s of the LQR feedback (0 plays the predicted torques open loop; the
    settle still uses the gain). gains: computed once by ``lqr_gains`` (None: here).
    stop_when_fallen ends the run at the first fallen step (checked every 10 ms).
    timestep overrides the MJCF's (s), for convergence checks. twin: a model from
    ``twin_for_replay`` to reuse (its box mass and actuator settings are changed).
    native: step in the compiled loop (``validate.native``) when it is available.
    """
    with captured_mujoco_warnings() as messages:
        m, ids = twin_for_replay(motion, timestep) if twin is None else twin
        gains = lqr_gains(m, ids, motion) if gains is None else gains
        with _motors_restored(m):
            fw = _forward_replay(m, ids, motion, float(feedback), gains, stop_when_fallen, native)
    return dataclasses.replace(fw, warnings=tuple(messages))


@contextlib.contextmanager
def _motors_restored(m: mujoco.MjModel) -> Iterator[None]:
    """Give the twin its plain motors back afterwards (the replay puts gains into their bias;
    a later ``lqr_gains`` on the same twin must linearise the bare motors)."""
    saved = m.actuator_ctrllimited.copy(), m.actuator_biastype.copy(), m.actuator_biasprm.copy()
    try:
        yield
    finally:
        m.actuator_ctrllimited[:], m.actuator_biastype[:], m.actuator_biasprm[:] = saved


def _forward_replay(m, ids, motion, scale, gains: LqrGains, stop_when_fallen, use_native: bool) -> ForwardReplay:
    body_weight = motion.skeleton.total_mass * motion.skeleton.gravity
    tau_lower, tau_upper = m.actuator_ctrlrange[:, 0].copy(), m.actuator_ctrlrange[:, 1].copy()
    dt = m.opt.timestep
    nv = m.nv
    steps = int(round(motion.duration / dt)) + 1
    s = np.minimum(motion.time[0] + dt * np.arange(steps), motion.time[-1])
    ref = _references(m, ids, motion, s, gains.offset_m)
    x_ref = np.hstack([ref["q"], ref["qd"]])
    g_idx = gains.at(s)
    K = gains.K * scale
    # tau = c[k] - K[g] x with c = tau_pred + K[g] x_ref (precomputed); each motor's own
    # joint gains go into its affine bias (integrated implicitly), the rest into ctrl.
    c = ref["tau"] + np.einsum("kij,kj->ki", K[g_idx], x_ref)
    K_off, bias = _split(K, ids.actuator_dof, nv)

    m.actuator_ctrllimited[:] = 0
    m.actuator_biastype[:] = mujoco.mjtBias.mjBIAS_AFFINE
    d = mujoco.MjData(m)
    _settle(m, ids, d, motion, gains, x_ref[0], ref["tau"][0], use_native)
    start_offset = d.qpos - x_ref[0, :nv]
    d.qvel[:] = motion.qd[0]

    feet = _foot_bodies(m, ids)
    cf_bodies = [b for f in feet for b in f]
    sites = [ids.pelvis_site, ids.head_site, *ids.heel_site, *ids.toe_site]
    h_ref, p_ref = ref["height"], ref["pitch"]
    rec = _Records(steps, m)
    box_changes = {int(k) for k in np.flatnonzero(np.diff(ref["box"])) + 1}

    def fallen_at(k: int) -> bool:
        return bool(_fallen(rec.site[k:k + 1], rec.x[k:k + 1], h_ref[k:k + 1], p_ref[k:k + 1], ids).any())

    t_wall = _time.perf_counter()
    n, diverged = _stepper(use_native)(m, d, c, g_idx, K_off, bias, rec, int(m.body_rootid[ids.box]), box_changes,
                                       lambda k: set_box_mass(m, ids, ref["box"][k]),
                                       fallen_at if stop_when_fallen else None)
    wall = _time.perf_counter() - t_wall
    fallen = _fallen(rec.site[:n], rec.x[:n], h_ref[:n], p_ref[:n], ids)
    fall_time = float(s[np.argmax(fallen)]) if fallen.any() else (float(s[n]) if diverged else None)
    grf, cop = _foot_loads(rec.cfrc[:n, cf_bodies], rec.com[:n], [len(f) for f in feet], LOADED_FRACTION * body_weight)
    site_rec = rec.site[:n, sites]
    q = rec.x[:n, :nv]
    return ForwardReplay(
        time=s[:n], q=q, qd=rec.x[:n, nv:], q_ref=ref["q"][:n], qd_ref=ref["qd"][:n], tau_pred=ref["tau"][:n],
        tau=rec.tau[:n], grf=grf, grf_pred=ref["grf"][:n], cop=cop,
        span=np.stack([site_rec[:, 2:4, 1], site_rec[:, 4:6, 1]], axis=2),
        height=site_rec[:, :2, 2], height_ref=h_ref[:n], pitch=q[:, 2] + q[:, 3], pitch_ref=p_ref[:n],
        tau_lower=tau_lower, tau_upper=tau_upper, gains=gains, feedback_scale=scale, fall_time=fall_time,
        end_time=float(s[n - 1]) if n else float(s[0]), diverged=diverged, start_offset=start_offset,
        wall_s=wall,
    )


def _fallen(site: np.ndarray, x: np.ndarray, h_ref: np.ndarray, p_ref: np.ndarray, ids: TwinIds) -> np.ndarray:
    """(S,) bool: the fall test of the module docstring for site positions (S, nsite, 3), x (S, 28)."""
    return ((np.abs(site[:, ids.pelvis_site, 2] - h_ref[:, 0]) > FALL_HEIGHT_M)
            | (np.abs(site[:, ids.head_site, 2] - h_ref[:, 1]) > FALL_HEIGHT_M)
            | (np.abs(x[:, 2] + x[:, 3] - p_ref) > FALL_PITCH_RAD))


def _split(K: np.ndarray, dof: np.ndarray, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """K (G, nu, 2nv) -> K without each motor's own-joint gains, and those as biasprm (G, nu, 3)."""
    a = np.arange(K.shape[1])
    kp, kd = K[:, a, dof].copy(), K[:, a, nv + dof].copy()
    K_off = K.copy()
    K_off[:, a, dof] = 0.0
    K_off[:, a, nv + dof] = 0.0
    return K_off, np.stack([np.zeros_like(kp), -kp, -kd], axis=2)


def _settle(m, ids, d, motion: Motion, gains: LqrGains, x0: np.ndarray, tau0: np.ndarray, use_native: bool) -> None:
    """Hold the twin at x0 (28,) with qd = 0 for SETTLE_S (first gain on); d keeps the result."""
    set_box_mass(m, ids, motion.box_mass[0])
    nv = m.nv
    target = x0.copy()
    target[nv:] = 0.0
    d.qpos[:] = target[:nv]
    K_off, bias = _split(gains.K[:1], ids.actuator_dof, nv)
    n = int(round(SETTLE_S / m.opt.timestep))
    c = np.tile(tau0 + gains.K[0] @ target, (n, 1))
    _stepper(use_native)(m, d, c, np.zeros(n, dtype=np.int32), K_off, bias, _Records(n, m), 0, set(), None, None)
    d.time = 0.0


class _Records:
    """Per-step records of S steps: x (S, 2nv), tau (S, nu) actuator forces, site (S, nsite, 3)
    positions, cfrc (S, nbody, 6) MuJoCo's cfrc_ext, com (S, 3) the root's subtree CoM."""

    def __init__(self, steps: int, m: mujoco.MjModel):
        self.x, self.tau = np.empty((steps, 2 * m.nv)), np.empty((steps, m.nu))
        self.site, self.cfrc = np.empty((steps, m.nsite, 3)), np.empty((steps, m.nbody, 6))
        self.com = np.empty((steps, 3))


def _stepper(use_native: bool):
    """The compiled stepping loop if wanted and available, else the Python one."""
    return _steps_native if use_native and _native.lqr_steps() is not None else _steps_python


def _steps_native(m, d, c, g_idx, K_off, bias, rec: _Records, root: int, box_changes, set_box, fallen_at):
    """The stepping loop in C (``validate.native``), in segments between box-mass changes and,
    when fallen_at is given, fall checks every FALL_CHECK_S. Returns (steps done, diverged)."""
    fn = _native.lqr_steps()
    steps = len(c)
    check = max(1, int(round(FALL_CHECK_S / m.opt.timestep)))
    ends = set(box_changes) | {steps}
    if fallen_at is not None:
        ends |= set(range(1, steps, check))  # rows 0, check, 2 check, .. are checked
    arrays = [np.ascontiguousarray(a) for a in (c, g_idx.astype(np.int32), K_off, bias)]
    g_now = ctypes.c_int(-1)
    addr = [a.ctypes.data for a in arrays] + [ctypes.addressof(g_now)] + [
        a.ctypes.data for a in (rec.x, rec.tau, rec.site, rec.cfrc, rec.com)]
    start = 0
    for end in sorted(e for e in ends if e > 0):
        if start in box_changes:
            set_box(start)
        done = fn(m._address, d._address, start, end - start, *addr, root)
        if done < end - start:
            return start + done, True
        if fallen_at is not None and (end - 1) % check == 0 and fallen_at(end - 1):
            return end, False
        start = end
    return steps, False


def _steps_python(m, d, c, g_idx, K_off, bias, rec: _Records, root: int, box_changes, set_box, fallen_at):
    """The stepping loop of ``_steps_native`` in Python (the fallback; the same arithmetic)."""
    steps, dt = len(c), m.opt.timestep
    check = max(1, int(round(FALL_CHECK_S / dt)))
    d_ctrl, act_force, site_xpos, cfrc_ext = d.ctrl, d.actuator_force, d.site_xpos, d.cfrc_ext
    com_root = d.subtree_com[root]
    step, rne, dot, sub = mujoco.mj_step, mujoco.mj_rnePostConstraint, np.dot, np.subtract
    get_state, qpos_qvel = mujoco.mj_getState, mujoco.mjtState.mjSTATE_QPOS | mujoco.mjtState.mjSTATE_QVEL
    biasprm, g_now, fb = m.actuator_biasprm, -1, np.empty(m.nu)
    # Plain ints and row views, made before the loop: indexing an array per step costs more.
    rows = zip(range(steps), g_idx.tolist(), list(c), list(rec.x), list(rec.tau), list(rec.site), list(rec.cfrc),
               list(rec.com), strict=True)
    for k, g, c_k, x, tau_k, site_k, cf_k, com_k in rows:
        get_state(m, d, x, qpos_qvel)  # [qpos, qvel] in one call
        if g != g_now:
            biasprm[:, :3] = bias[g]
            K_g = K_off[g]
            g_now = g
        if k in box_changes:
            set_box(k)
        sub(c_k, dot(K_g, x, out=fb), out=d_ctrl)
        step(m, d)  # what is read below belongs to step k's state
        if d.time < (k + 0.5) * dt:  # MuJoCo reset an unstable state (time back to 0)
            return k, True
        rne(m, d)
        tau_k[:] = act_force
        site_k[:] = site_xpos
        cf_k[:] = cfrc_ext
        com_k[:] = com_root
        if fallen_at is not None and k % check == 0 and fallen_at(k):
            return k + 1, False
    return steps, False


def _foot_loads(cf: np.ndarray, c: np.ndarray, per_foot: list[int], loaded_n: float):
    """Per-foot floor force (S, 2, 2) and CoP y (S, 2) from cfrc_ext.

    cf (S, B, 6): MuJoCo's com-based external wrench [torque, force] on each foot body
    (feet in SIDES order, per_foot bodies each), about c (S, 3). The floor is z = 0, so
    the CoP y follows from the moment about x: tau_x = (y - c_y) F_z + c_z F_y.
    """
    grf = np.empty((len(cf), 2, 2))
    cop = np.full((len(cf), 2), np.nan)
    start = 0
    for f, nb in enumerate(per_foot):
        w = cf[:, start:start + nb].sum(axis=1)
        start += nb
        fy, fz, tx = w[:, 4], w[:, 5], w[:, 0]
        grf[:, f, 0], grf[:, f, 1] = fy, fz
        ok = fz > loaded_n
        cop[ok, f] = c[ok, 1] + (tx[ok] - c[ok, 2] * fy[ok]) / fz[ok]
    return grf, cop
