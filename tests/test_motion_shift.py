"""shift_motion moves and mirrors a phase; mirrored twice it is the phase again."""

from __future__ import annotations

import numpy as np

from deliversim.dynamics.functions import CONTACT_KEYS
from deliversim.motion.fixtures import arm_raise
from deliversim.motion.shift import CONTACT_MIRROR, MIRROR, shift_motion
from deliversim.tasks.gait import mirror_forces


def test_mirror_swaps_the_legs_and_their_contact_points():
    cols = [(side, point, axis) for side, point in CONTACT_KEYS for axis in "yz"]  # f_contact's columns
    other = {"r": "l", "l": "r"}
    assert [cols[k] for k in CONTACT_MIRROR] == [(other[s], p, a) for s, p, a in cols]
    f = np.arange(24.0).reshape(2, 12)
    np.testing.assert_array_equal(f[:, CONTACT_MIRROR], mirror_forces(f))
    assert sorted(MIRROR) == list(range(14)) and list(MIRROR[MIRROR]) == list(range(14))


def test_shift_moves_forward_and_later_and_relabels(skeleton):
    m = arm_raise(skeleton, duration=0.5, amplitude={"hip_r": -0.3, "knee_r": 0.2})
    s = shift_motion(m, 0.7, True, "carry", t0=2.0)
    np.testing.assert_allclose(s.q[:, 0], m.q[:, 0] + 0.7)
    np.testing.assert_allclose(s.time, m.time + 2.0)
    np.testing.assert_allclose(s.q[:, 10:12], m.q[:, 6:8])  # the right hip and knee now on the left
    assert set(s.phase) == {"carry"}
    back = shift_motion(s, -0.7, True, "lift", t0=-2.0)
    for a in ("q", "qd", "qdd", "tau", "f_contact", "time"):
        np.testing.assert_allclose(getattr(back, a), getattr(m, a), atol=1e-12)
