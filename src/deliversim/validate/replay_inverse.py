"""Inverse replay: the predicted motion through MuJoCo's ``mj_inverse``.

Contacts and joint limits are off (``mjDSBL_CONSTRAINT``); the predicted contact forces
are applied as external loads through ``xfrc_applied`` (force at the body CoM ``xipos``
plus the moment ``(p - xipos) x F`` of a force F acting at the contact site p), and the
box is the hand's point mass ``body_mass[box] = motion.box_mass[i]``.

MuJoCo's ``qfrc_inverse`` is the total generalised force the motion needs (its docs: it
equals ``qfrc_applied + J' xfrc_applied + qfrc_actuator``), so the joint torques MuJoCo
asks for are ``qfrc_inverse - J' xfrc_applied``, with ``J' xfrc_applied`` formed by
``mj_applyFT``. Their first three entries are the root residual: the force the
unactuated global DOFs would need, zero when the predicted loads balance the body.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from deliversim.motion.motion import Motion
from deliversim.validate.twin import TwinIds, load_twin, set_box_mass


@dataclass(frozen=True)
class InverseReplay:
    """Per-sample result, N = len(motion.time).

    tau (N, 14): MuJoCo's generalised forces for the predicted q, qd, qdd and loads
        (N m; N for global_y, global_z); tau[:, :3] is the root residual.
    xfrc (N, nbody, 6): the external wrenches applied (world force N, torque N m at xipos).
    """

    tau: np.ndarray
    xfrc: np.ndarray

    @property
    def root_residual(self) -> np.ndarray:
        """(N, 3) force the unactuated DOFs would need: N, N, N m."""
        return self.tau[:, :3]


def contact_wrenches(m: mujoco.MjModel, d: mujoco.MjData, ids: TwinIds, f_contact: np.ndarray) -> np.ndarray:
    """(nbody, 6) xfrc_applied for one sample's f_contact (12,) (N, world y and z).

    Needs d's kinematics (site_xpos, xipos) to be current.
    """
    fy, fz = np.reshape(f_contact, (-1, 2)).T
    r = d.site_xpos[ids.contact_site] - d.xipos[ids.contact_body]
    wrench = np.zeros((len(fy), 6))
    wrench[:, 1], wrench[:, 2] = fy, fz
    # r x F with F = (0, fy, fz), written out (np.cross costs 10x more on six rows)
    wrench[:, 3] = r[:, 1] * fz - r[:, 2] * fy
    wrench[:, 4] = -r[:, 0] * fz
    wrench[:, 5] = r[:, 0] * fy
    xfrc = np.zeros((m.nbody, 6))
    np.add.at(xfrc, ids.contact_body, wrench)
    return xfrc


def generalised_external(m: mujoco.MjModel, d: mujoco.MjData, xfrc: np.ndarray) -> np.ndarray:
    """J' xfrc (nv,): the generalised force of body wrenches applied at the body CoMs."""
    out = np.zeros(m.nv)
    for b in np.flatnonzero(np.any(xfrc != 0.0, axis=1)):
        mujoco.mj_applyFT(m, d, xfrc[b, :3], xfrc[b, 3:], d.xipos[b], int(b), out)
    return out


def inverse_replay(motion: Motion, twin: tuple[mujoco.MjModel, TwinIds] | None = None) -> InverseReplay:
    """Run mj_inverse at every sample of ``motion`` (see the module docstring)."""
    m, ids = load_twin(motion.skeleton) if twin is None else twin
    flags, box_mass = int(m.opt.disableflags), float(m.body_mass[ids.box])
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    d = mujoco.MjData(m)
    n = len(motion.time)
    tau = np.empty((n, m.nv))
    xfrcs = np.empty((n, m.nbody, 6))
    try:
        for i in range(n):
            set_box_mass(m, ids, motion.box_mass[i])
            d.qpos[:] = motion.q[i]
            d.qvel[:] = motion.qd[i]
            d.qacc[:] = motion.qdd[i]
            mujoco.mj_kinematics(m, d)
            xfrc = contact_wrenches(m, d, ids, motion.f_contact[i])
            d.xfrc_applied[:] = xfrc
            mujoco.mj_inverse(m, d)
            tau[i] = d.qfrc_inverse - generalised_external(m, d, xfrc)
            xfrcs[i] = xfrc
    finally:  # a model passed in comes back as it was
        m.opt.disableflags = flags
        set_box_mass(m, ids, box_mass)
    return InverseReplay(tau=tau, xfrc=xfrcs)
