"""The walking models: which formulation the carrying step and the delivery's walking phases
use (issue 15, item 4). A model is a set of defaults for the settings' fields; any field
given as well wins over it (CarrySettings.for_model, DeliverySettings.for_model, the
`model` key of [carry] and [deliver], --model).

- 'thesis': the thesis's formulation (chapters 5 and 6): flat landings joined at heel
  strike, the trailing foot pivoting on its ball to toe-off, the torque-squared effort,
  rigid feet, no passive structures; reproduces the thesis's figures.
- 'human': extended where human physiology differs (docs/findings/carrying.md): the heel
  lands and rolls down over 0.3 of a step (Perry & Burnfield 2010's heel rocker), the steps
  join at mid-stance (C2 joins), the push-off rolls off the toes' tip over 0.1 of a step
  (forefoot rocker), the pelvis within 5 deg of level, passive joint moments (Riener &
  Edrich 1999) and an elastic Achilles tendon (600 N m/rad; Shamaei et al. 2013) left out
  of the effort, the joint accelerations' term of Falisse et al. 2019, and force and torque
  rates of 1e-4 in the step (the transitions keep theirs: transition.transition_numerics).
"""

from __future__ import annotations

from dataclasses import replace

from deliversim.cli_errors import UsageError
from deliversim.tasks.carry import HEEL_ROCKER_END, PELVIS_TILT_DEG, carry_numerics
from deliversim.tasks.settings import Numerics

MODELS = ("thesis", "human")
HUMAN_RATES = 1e-4  # the step's force- and torque-rate weights (carry_numerics: 1e-3)
HUMAN_JOINT_ACCELERATION = 0.01  # Numerics.joint_acceleration
HUMAN_ANKLE_TENDON = 600.0  # N m/rad, Numerics.ankle_tendon


def human_numerics() -> Numerics:
    """The human model's walking numerics: carry_numerics() with its objective's terms."""
    return replace(carry_numerics(), force_rate=HUMAN_RATES, torque_rate=HUMAN_RATES, passive_moments=True,
                   joint_acceleration=HUMAN_JOINT_ACCELERATION, ankle_tendon=HUMAN_ANKLE_TENDON)


def model_fields(model: str) -> dict:
    """The fields a walking model sets (CarrySettings's and DeliverySettings's names)."""
    if model not in MODELS:
        raise UsageError(f"model = {model!r} is not one of {', '.join(MODELS)}")
    if model == "thesis":
        return {"landing": "flat", "join": "heel_strike", "rocker_end": HEEL_ROCKER_END, "toe_roll": 0.0,
                "pelvis_tilt": PELVIS_TILT_DEG, "numerics": carry_numerics()}
    return {"landing": "heel", "join": "mid_stance", "rocker_end": 0.3, "toe_roll": 0.1, "pelvis_tilt": 5.0,
            "numerics": human_numerics()}
