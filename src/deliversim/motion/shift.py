"""Moving a solved phase along the floor and mirroring it (legs swapped): how one carrying
step becomes a walk, and how phases solved in their own frames join (tasks.deliver)."""

from __future__ import annotations

import numpy as np

from deliversim.motion.motion import Motion

# Joint-space mirror: swap right (6..9) and left (10..13) leg DOFs.
MIRROR = np.array([0, 1, 2, 3, 4, 5, 10, 11, 12, 13, 6, 7, 8, 9])
# f_contact columns: the right foot's six (heel, ball, toe; y, z) first, then the left's.
CONTACT_MIRROR = np.r_[6:12, 0:6]


def shift_motion(m: Motion, dy: float, mirror: bool, phase: str, t0: float = 0.0) -> Motion:
    """m moved dy (m) forward and t0 (s) later, legs swapped when mirror, every sample
    labelled phase."""
    q, qd, qdd, tau, f = m.q.copy(), m.qd, m.qdd, m.tau, m.f_contact
    if mirror:
        q, qd, qdd, tau, f = q[:, MIRROR], qd[:, MIRROR], qdd[:, MIRROR], tau[:, MIRROR], f[:, CONTACT_MIRROR]
    q[:, 0] += dy
    info = {phase: next(iter(m.info.values()))} if len(m.info) == 1 else {}  # its one phase's facts, renamed
    labels = np.array([phase] * len(m.time))
    return Motion(m.skeleton, m.time + t0, q, qd, qdd, tau, f, m.box_mass, labels, info=info)
