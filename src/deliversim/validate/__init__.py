"""MuJoCo replay of a predicted motion and its validation report (see DESIGN.md).

    validate_motion(motion, out_dir=None) -> dict     both replays, metrics, checks
    validate_run_dir(run_dir) -> dict                 the same for a run folder; writes
                                                      validation.json, figures/validation_grf.png
    inverse_replay(motion) -> InverseReplay           mj_inverse with the predicted loads
    forward_replay(motion, feedback=1.0) -> ForwardReplay   simulation with contacts and LQR
    lqr_gains(m, ids, motion) -> LqrGains            time-varying LQR from mjd_transitionFD
"""

from deliversim.validate.lqr import LqrGains, lqr_gains, penetration_offset
from deliversim.validate.replay_forward import ForwardReplay, forward_replay
from deliversim.validate.replay_inverse import InverseReplay, inverse_replay
from deliversim.validate.report import (
    ValidationInputError,
    check_motion,
    read_run_dir,
    summary_lines,
    validate_motion,
    validate_run_dir,
)

__all__ = [
    "ForwardReplay",
    "InverseReplay",
    "LqrGains",
    "ValidationInputError",
    "check_motion",
    "forward_replay",
    "inverse_replay",
    "lqr_gains",
    "penetration_offset",
    "read_run_dir",
    "summary_lines",
    "validate_motion",
    "validate_run_dir",
]
