"""C2 joins between phases: the accelerations and contact forces of one phase's end are the
next phase's start (positions and velocities are joined by each task), so q, qd, qdd and
the contact forces, hence the torques, are continuous across a delivery's phase joins.

Both helpers add equality constraints on the first (row 0) or last (row -1) sample and
skip the entries that the bounds already fix (a redundant row makes the constraint
Jacobian rank deficient).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from deliversim.dynamics.functions import N_CONTACT
from deliversim.tasks.gait import boundary_equal, end_entries
from deliversim.tasks.problem import PhaseProblem


def second_derivative_rows(pb: PhaseProblem, row: int) -> ca.SX:
    """u''(s) (n_u, 1) SX, d^2/ds^2 of every spline column at sample row (0 or -1)."""
    return ca.mtimes(ca.DM(pb.N2[[row]]), pb.C).T


def match_acceleration(pb: PhaseProblem, name: str, row: int, udd, cols=None) -> None:
    """d^2 u / dt^2 at sample row equal to udd (n_u,) (SX parameter or array), for the
    columns cols (default all)."""
    cols = range(pb.coords.n_independent) if cols is None else cols
    cols = list(cols)
    expr = second_derivative_rows(pb, row)[cols] - pb.T**2 * udd[cols]
    boundary_equal(pb, name, expr, [end_entries(pb.layout.n_ctrl, c, "a0" if row == 0 else "a1") for c in cols])


def match_forces(pb: PhaseProblem, name: str, row: int, f) -> None:
    """Contact forces at sample row equal to f (12,) (N; SX parameter), scaled by the
    weight; entries whose force the schedule fixes at 0 are left out."""
    fixed = forces_fixed_zero(pb, row)
    keep = [k for k in range(2 * N_CONTACT) if not fixed[k]]
    if keep:
        pb.equal(name, (pb.F_scaled[row, :].T - f / pb.weight)[keep])


def forces_fixed_zero(pb, row: int) -> np.ndarray:
    """(12,) bool: the contact-force entries the bounds hold at 0 at sample row."""
    sl = pb.layout.slices()["F"]
    S = pb.layout.n_samples
    return (pb.lbx[sl] == pb.ubx[sl]).reshape((S, 2 * N_CONTACT), order="F")[row]
