"""The box keep-out shared by the tasks: the box (at the hand) clear of trunk and legs.

(Planted feet are not constraints here: see deliversim.tasks.coordinates and .gait.)
"""

from __future__ import annotations

import casadi as ca

from deliversim.tasks.clearance import BOX_CLEARANCE
from deliversim.tasks.problem import PhaseProblem


def box_clear_of_body(pb: PhaseProblem) -> None:
    """At every sample the box (at the hand) keeps BOX_CLEARANCE from the body points."""
    hand = pb.pos("hand")
    for name, r in BOX_CLEARANCE.items():
        d = hand - pb.pos(name)
        pb.constrain(f"collision_{name}", ca.sum2(d**2), r**2, ca.inf)
