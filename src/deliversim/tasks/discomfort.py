"""Joint discomfort (thesis eq 6.1): squared deviation from a reference posture,
normalised by each joint's range, integrated over the phase."""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from deliversim.tasks.problem import PhaseProblem


def discomfort(pb: PhaseProblem, q_hat, dofs: Sequence[int]) -> ca.SX:
    """sum_i int ((q_i - q_hat_i) / (q_i^U - q_i^L))^2 dt over the DOFs `dofs` (s, SX scalar).

    q_hat: (14,) reference posture (rad; numpy or SX column)."""
    skel = pb.skel
    dofs = list(dofs)
    rng = skel.q_upper[dofs] - skel.q_lower[dofs]
    S = pb.num.n_samples
    ref = ca.repmat(ca.reshape(q_hat, -1, 1)[dofs].T, S, 1)
    dev = (pb.q[:, dofs] - ref) / ca.DM(np.tile(rng, (S, 1)))
    return pb.trapezoid(ca.sum2(dev**2))
