"""The muscles' force-velocity relation at the joints: what a torque costs at speed.

A muscle shortening fast gives less force for the same activation (Hill 1938), one
lengthening gives more. Applied to a joint's active torque: the torque's share of its
strength at the joint's speed is tau / (range * f(v)), with v the normalised lengthening
speed of the muscles that make the torque, v = -omega * sign(tau) / OMEGA_MAX (concentric:
torque and motion the same way, v < 0) and f the smooth force-velocity curve of De Groote
et al. (2016), "Evaluation of direct collocation optimal control problem formulations for
solving the muscle redundancy problem", Ann. Biomed. Eng. 44(10), eq. 5 (f(0) = 1,
f(-1) = 0, f(1) = 1.8). The effort then prices fast concentric motion the way activation
does; the torque limits stay isometric. Why and what it changes:
docs/findings/carrying.md, "The muscles' force-velocity relation".
"""

from __future__ import annotations

import casadi as ca
import numpy as np

# De Groote et al. (2016), eq. 5: f(v) = D1 log(D2 v + D3 + sqrt((D2 v + D3)^2 + 1)) + D4.
D1, D2, D3, D4 = -0.318, -8.149, -0.374, 0.886
# rad/s, the joints' highest shortening speed: the fibres' 10 optimal lengths a second
# (the curve's v = -1) over their moment arms, for example the tibialis anterior's 6.8 cm
# fibres on a 4 cm arm, 17 rad/s, the vasti's 9 cm on 4.5 cm, 20 rad/s (Arnold et al. 2010,
# "A model of the lower limb for analysis of human movement", Ann. Biomed. Eng. 38(2)).
OMEGA_MAX = 20.0
F_FLOOR = 0.05  # the factor's smooth floor: finite cost beyond OMEGA_MAX
TAU_SMOOTH = 1.0  # N m, the width of the torque's smooth sign


def velocity_factor(omega, tau, xp=np):
    """f(v) >= F_FLOOR (dimensionless) for joint speeds omega (rad/s) and active torques tau
    (N m), elementwise on arrays of one shape (numpy, or CasADi with xp=ca)."""
    sqrt, log, tanh = (np.sqrt, np.log, np.tanh) if xp is np else (ca.sqrt, ca.log, ca.tanh)
    v = -omega * tanh(tau / TAU_SMOOTH) / OMEGA_MAX
    a = D2 * v + D3
    f = D1 * log(a + sqrt(a * a + 1.0)) + D4
    return 0.5 * (f + F_FLOOR + sqrt((f - F_FLOOR) ** 2 + 1e-4))  # smooth max(f, F_FLOOR)

