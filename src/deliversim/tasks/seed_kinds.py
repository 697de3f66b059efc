"""The problems that the stored seeds (deliversim.tasks.seeds) are solutions of, by seed kind:
what scripts/make_seeds.py solves and polishes and tests/test_seeds.py checks."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from deliversim.model.skeleton import Skeleton
from deliversim.tasks.carry import carry_numerics, carry_problem
from deliversim.tasks.carry_midstance import mid_stance_problem
from deliversim.tasks.deliver import DeliverySettings
from deliversim.tasks.deliver_mid import TRANSITION_TOE_ROLL
from deliversim.tasks.lift import lift_problem
from deliversim.tasks.problem import CompiledPhase
from deliversim.tasks.settings import Numerics
from deliversim.tasks.transition import KINDS, transition_numerics, transition_problem


def seed_problems(skel: Skeleton, numerics: dict | None = None) -> dict[str, Callable[[], CompiledPhase]]:
    """{seed kind: a builder of its problem}, on the default numerics or with the fields
    in `numerics` replaced."""

    def num(n: Numerics) -> Numerics:
        return replace(n, **(numerics or {}))

    out = {
        "lift": lambda: lift_problem(skel, num(Numerics()), False),
        "lift_still": lambda: lift_problem(skel, num(Numerics()), False, True),
        "lift_from_state": lambda: lift_problem(skel, num(Numerics()), True),
        "lift_from_still": lambda: lift_problem(skel, num(Numerics()), True, False, True),
        "carry": lambda: carry_problem(skel, num(carry_numerics())),
        "carry_mid": lambda: mid_stance_problem(skel, num(carry_numerics())),
    }
    for kind in (k for k in KINDS if k != "start_mid3"):  # the three-step start: the human model's only
        out[f"transition_{kind}"] = lambda kind=kind: transition_problem(skel, num(transition_numerics(kind)), kind)
    # The human model's delivery (tasks.walking_model): its own step and mid-stance transitions.
    h = DeliverySettings.for_model("human")
    out["carry_mid_human"] = lambda: mid_stance_problem(skel, num(h.numerics), h.rocker_end, h.toe_roll,
                                                        np.radians(h.pelvis_tilt))
    roll = min(h.toe_roll, TRANSITION_TOE_ROLL)  # as the delivery's (deliver_mid.transition_of)
    for kind in ("start_mid", "start_mid3", "stop_mid"):
        out[f"transition_{kind}_human"] = lambda kind=kind: transition_problem(
            skel, num(transition_numerics(kind, h.numerics)), kind, roll, h.rocker_end)
    return out
