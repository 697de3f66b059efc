"""Time-varying LQR along a predicted motion, from MuJoCo's own linearisation.

State x = [q, qd] (28,) in DOF order (MuJoCo's qpos, qvel); control u (11,) the motor
torques. Reference: the prediction lowered by the contact offset (``penetration_offset``,
the depth at which MuJoCo's soft feet carry the first, static sample with no root force).
Linearisation: ``mujoco.mjd_transitionFD`` (forward differences, FD_EPS) at every
LINEARISE_STRIDE-th sample (about every LINEARISE_DT_S on the dense output; and the
last), at the reference state and predicted torque, linear in time between; the contact
set is MuJoCo's at the reference state, checked against the prediction's loaded points.
Gains on a LQR_STEP_S grid (the torque held n = LQR_STEP_S / timestep steps: A^n and
(I + A + .. + A^(n-1)) B), finite-horizon Riccati backwards from the stationary cost of
the last sample (``stationary_cost``, by doubling). Each motor's gains on its own joint go
into its affine bias, which MuJoCo's discrete integrator treats implicitly.
Cost (Bryson's rule): R = diag(1 / (TORQUE_FRACTION tau_max)^2); Q = C' W C on the centre
of mass relative to the loaded contact points (COM_SUPPORT_M, COM_RATE_MPS), the trunk
pitch (PITCH_RAD) and a weak pull to the reference posture (JOINT_RAD, RATE_RADPS).
Record of what was tried and measured: docs/findings/lqr_replay.md.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass

import mujoco
import numpy as np
import scipy.linalg

from deliversim.motion.motion import Motion
from deliversim.validate.twin import TwinIds, set_box_mass

LQR_STEP_S = 0.005  # s, grid of the gains (5 sim steps; 10 ms loses the light toes, see findings)
FD_EPS = 1e-4  # finite-difference step of mjd_transitionFD (1e-6: solver noise on the light toes)
LOADED_FRACTION = 0.01  # of body weight: a contact point carrying more is in its contact set
COM_SUPPORT_M = 0.02  # m, tolerated CoM offset from the support
COM_RATE_MPS = 0.2  # m/s, tolerated CoM velocity error relative to the support
PITCH_RAD = 0.05  # rad (about 3 deg), tolerated trunk pitch error
JOINT_RAD = 0.2  # rad (m for global_y, global_z), tolerated coordinate error
RATE_RADPS = 2.0  # rad/s (m/s), tolerated velocity error
OFFSET_BRACKET_M = (-0.02, 0.02)  # m, search interval of the contact offset
LINEARISE_STRIDE = 2  # linearise every stride-th sample (and the last), linear in time between (findings)
LINEARISE_DT_S = 0.045  # s; on a denser reference (the 200 Hz output) linearise about this often
TORQUE_FRACTION = 1.0  # tolerated feedback torque as a fraction of each motor's limit (R)


@dataclass(frozen=True)
class LqrGains:
    """Gains on the grid time (G,) (motion clock, s): K (G, 11, 28) maps x_ref - x to torque.

    offset_m: contact offset (m, the reference's global_z is lowered by it).
    contact_agreement (N, 6) bool: MuJoCo's contact at the reference agrees with the
    prediction's contact set. linearise_s, riccati_s: wall seconds of each part.
    """

    time: np.ndarray
    K: np.ndarray
    offset_m: float
    contact_agreement: np.ndarray
    linearise_s: float
    riccati_s: float

    @property
    def wall_s(self) -> float:
        return self.linearise_s + self.riccati_s

    def at(self, s: np.ndarray) -> np.ndarray:
        """Grid index (S,) of the interval holding each time s (S,)."""
        h = self.time[1] - self.time[0] if len(self.time) > 1 else 1.0
        return np.clip(np.floor((s - self.time[0]) / h + 1e-9).astype(int), 0, len(self.time) - 1)


def reference_state(motion: Motion, i: int, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """(q, qd) (14,) of sample i, lowered by offset (m)."""
    q = motion.q[i].copy()
    q[1] -= offset
    return q, motion.qd[i]


def _root_inverse(m, d, ids, motion: Motion, i: int, offset: float) -> np.ndarray:
    """Root force (3,) MuJoCo's inverse dynamics (contacts on) needs at sample i."""
    set_box_mass(m, ids, motion.box_mass[i])
    d.qpos[:], d.qvel[:] = reference_state(motion, i, offset)
    d.qacc[:] = motion.qdd[i]
    mujoco.mj_inverse(m, d)
    return d.qfrc_inverse[:3].copy()


def _inverse_mode(m):
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_INVDISCRETE


def penetration_offset(m: mujoco.MjModel, ids: TwinIds, motion: Motion) -> float:
    """Depth (m) to lower the first sample by so MuJoCo's inverse dynamics needs no vertical
    root force there (bisection on OFFSET_BRACKET_M)."""
    _inverse_mode(m)
    d = mujoco.MjData(m)
    lo, hi = OFFSET_BRACKET_M
    f_lo = _root_inverse(m, d, ids, motion, 0, lo)[1]
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        f = _root_inverse(m, d, ids, motion, 0, mid)[1]
        if np.sign(f) == np.sign(f_lo):
            lo, f_lo = mid, f
        else:
            hi = mid
    return 0.5 * (lo + hi)


def root_residual(m: mujoco.MjModel, ids: TwinIds, motion: Motion, offset: float) -> np.ndarray:
    """(N, 3) root force (N, N, N m) MuJoCo's inverse dynamics with contacts needs per sample."""
    _inverse_mode(m)
    d = mujoco.MjData(m)
    return np.array([_root_inverse(m, d, ids, motion, i, offset) for i in range(len(motion.time))])


def contact_set(motion: Motion) -> np.ndarray:
    """(N, 6) bool: the prediction's loaded contact points (CONTACT_KEYS order)."""
    bw = motion.skeleton.total_mass * motion.skeleton.gravity
    return motion.f_contact[:, 1::2] > LOADED_FRACTION * bw


def _cost(m, d, ids, loaded: np.ndarray, nv: int) -> np.ndarray:
    """Q (2nv, 2nv) at d's (current) kinematics; see the module docstring."""
    rows, w = [], []
    jc = np.zeros((3, nv))
    mujoco.mj_jacSubtreeCom(m, d, jc, int(m.body_rootid[ids.box]))
    sup = np.zeros(nv)
    sites = ids.contact_site[loaded]
    js = np.zeros((3, nv))
    for s in sites:
        mujoco.mj_jacSite(m, d, js, None, int(s))
        sup += js[1] / len(sites)
    rel = jc[1] - sup if len(sites) else jc[1]
    z = np.zeros(nv)
    pitch = np.zeros(nv)
    pitch[2] = pitch[3] = 1.0
    for r, tol in ((np.r_[rel, z], COM_SUPPORT_M), (np.r_[z, rel], COM_RATE_MPS), (np.r_[pitch, z], PITCH_RAD)):
        rows.append(r)
        w.append(tol**-2)
    C = np.array(rows)
    Q = C.T @ (np.array(w)[:, None] * C)
    Q += np.diag(np.r_[np.full(nv, JOINT_RAD**-2), np.full(nv, RATE_RADPS**-2)])
    return Q


def _hold(A: np.ndarray, B: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A^n and (I + A + .. + A^(n-1)) B: n steps with the control held (batched: A (..., nx, nx))."""
    An, S, AkB = A, B.copy(), B
    for _ in range(n - 1):
        AkB = A @ AkB
        S += AkB
        An = A @ An
    return (An if n > 1 else A.copy()), S


def linearised_samples(n: int, stride: int | None = None) -> np.ndarray:
    """Indices (L,) of the samples linearised: every stride-th of n (LINEARISE_STRIDE), and the last."""
    stride = LINEARISE_STRIDE if stride is None else stride
    return np.unique(np.r_[np.arange(0, n, stride), n - 1])


def linearise_stride(t: np.ndarray) -> int:
    """LINEARISE_STRIDE on a sampled reference; on the dense output (rows at most 7.5 ms
    apart: 200 Hz) every row about LINEARISE_DT_S, as every second sample of a walking phase."""
    dt = float(np.median(np.diff(t))) if len(t) > 1 else LINEARISE_DT_S
    return LINEARISE_STRIDE if dt > 0.0075 else max(LINEARISE_STRIDE, int(round(LINEARISE_DT_S / dt)))


def linearise(m: mujoco.MjModel, ids: TwinIds, motion: Motion, offset: float, stride: int | None = None):
    """Per sample: A_h (N, 28, 28), B_h (N, 28, 11), Q (N, 28, 28) (at the samples of
    ``linearised_samples``, linear in time between them), contact agreement (N, 6)."""
    n_hold = max(1, int(round(LQR_STEP_S / m.opt.timestep)))
    nv, nu = m.nv, m.nu
    d = mujoco.MjData(m)
    loaded = contact_set(motion)
    N = len(motion.time)
    li = linearised_samples(N, linearise_stride(motion.time) if stride is None else stride)
    lin, L = set(li.tolist()), len(li)
    As, Bs, Qs = np.empty((L, 2 * nv, 2 * nv)), np.empty((L, 2 * nv, nu)), np.empty((L, 2 * nv, 2 * nv))
    agree = np.empty((N, len(ids.contact_geom)), dtype=bool)
    q, qd, tau = motion.q.copy(), motion.qd, motion.tau[:, 3:]
    q[:, 1] -= offset  # reference_state
    j = 0
    for i in range(N):
        set_box_mass(m, ids, motion.box_mass[i])
        d.qpos[:], d.qvel[:], d.ctrl[:] = q[i], qd[i], tau[i]
        mujoco.mj_forward(m, d)
        agree[i] = np.isin(ids.contact_geom, d.contact.geom[:d.ncon]) == loaded[i]
        if i in lin:
            mujoco.mjd_transitionFD(m, d, FD_EPS, False, As[j], Bs[j], None, None)
            Qs[j] = _cost(m, d, ids, loaded[i], nv)
            j += 1
    As, Bs = _hold(As, Bs, n_hold)
    t = motion.time
    return _interpolate(As, li, t), _interpolate(Bs, li, t), _interpolate(Qs, li, t), agree


def _interpolate(X: np.ndarray, li: np.ndarray, t: np.ndarray) -> np.ndarray:
    """X (L, ...) at the samples li (L,) -> (N, ...) at every sample of t (N,), linear in time."""
    if len(li) == len(t):
        return X
    k = np.clip(np.searchsorted(t[li], t, side="right"), 1, len(li) - 1)  # t[li[k-1]] <= t < t[li[k]]
    w = ((t - t[li[k - 1]]) / (t[li[k]] - t[li[k - 1]]))[:, None, None]
    return (1.0 - w) * X[k - 1] + w * X[k]


def stationary_cost(A, B, Q, R, tol: float = 1e-12, max_iter: int = 60) -> np.ndarray:
    """P (nx, nx) of the discrete algebraic Riccati equation, by structure-preserving doubling
    (quadratic convergence, 15 iterations here; a tenth of the time of scipy's
    solve_discrete_are, which it agrees with to 1e-8 in P and 1e-9 in the gain, see
    findings); scipy's solver if doubling does not converge, Q if neither does."""
    eye = np.eye(len(A))
    Ak, Gk, Hk = A, B @ np.linalg.solve(R, B.T), Q
    try:
        for _ in range(max_iter):
            W = eye + Gk @ Hk
            WA, WG = np.linalg.solve(W, Ak), np.linalg.solve(W, Gk)
            H = Hk + Ak.T @ Hk @ WA
            Gk, Ak = Gk + Ak @ WG @ Ak.T, Ak @ WA
            done = np.abs(H - Hk).max() <= tol * np.abs(H).max()
            Hk = 0.5 * (H + H.T)
            if done and np.isfinite(Hk).all():
                return Hk
    except np.linalg.LinAlgError:
        pass
    try:
        return scipy.linalg.solve_discrete_are(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError):
        return Q.copy()


def riccati(As, Bs, Qs, R, idx: np.ndarray) -> np.ndarray:
    """Finite-horizon discrete Riccati on the grid: (G, nu, nx) gains, grid g using sample idx[g].

    With M = [B A]: M' P M holds B' P B, F = B' P A and A' P A; K = (R + B' P B)^-1 F by
    Cholesky (R + B' P B is positive definite), P <- Q + A' P A - F' K. Three small products
    a step on preallocated arrays: the cost is in the per-call overhead.
    """
    G, nx, nu = len(idx), Bs.shape[1], Bs.shape[2]
    K = np.empty((G, nu, nx))
    P = stationary_cost(As[idx[-1]], Bs[idx[-1]], Qs[idx[-1]], R)  # the body keeps standing after the end
    M = np.concatenate([Bs, As], axis=2)  # (N, nx, nu + nx)
    MT = M.transpose(0, 2, 1).copy()
    PM, MPM, FK = np.empty((nx, nu + nx)), np.empty((nu + nx, nu + nx)), np.empty((nx, nx))
    S, F, APA = MPM[:nu, :nu], MPM[:nu, nu:], MPM[nu:, nu:]
    mm, posv = np.matmul, scipy.linalg.lapack.dposv
    for g, i in zip(range(G - 1, -1, -1), idx[::-1].tolist(), strict=True):
        mm(P, M[i], out=PM)
        mm(MT[i], PM, out=MPM)
        S += R
        _, Kg, info = posv(S, F)
        if info != 0:
            Kg = np.linalg.solve(S, F)
        K[g] = Kg
        mm(F.T, Kg, out=FK)
        APA -= FK
        APA += Qs[i]
        P = APA + APA.T
        P *= 0.5
    return K


def lqr_gains(m: mujoco.MjModel, ids: TwinIds, motion: Motion, offset: float | None = None) -> LqrGains:
    """The time-varying gains of the module docstring (m's integrator and timestep are used)."""
    t = _time.perf_counter()
    offset = penetration_offset(m, ids, motion) if offset is None else offset
    As, Bs, Qs, agree = linearise(m, ids, motion, offset)
    t_lin = _time.perf_counter() - t
    t = _time.perf_counter()
    tau_max = np.maximum(np.abs(m.actuator_ctrlrange[:, 0]), np.abs(m.actuator_ctrlrange[:, 1]))
    R = np.diag((TORQUE_FRACTION * tau_max) ** -2.0)
    grid = motion.time[0] + LQR_STEP_S * np.arange(int(np.ceil(motion.duration / LQR_STEP_S - 1e-9)) + 1)
    mid = np.minimum(grid + 0.5 * LQR_STEP_S, motion.time[-1])
    idx = np.clip(np.searchsorted(motion.time, mid), 1, len(motion.time) - 1)
    idx -= (mid - motion.time[idx - 1]) < (motion.time[idx] - mid)  # the nearest sample
    K = riccati(As, Bs, Qs, R, idx)
    return LqrGains(grid, K, float(offset), agree, t_lin, _time.perf_counter() - t)

