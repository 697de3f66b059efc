"""Joint ranges of the predicted carrying step against published normal walking.

    .venv/bin/python scripts/gait_kinematics.py [--discomfort C_J]

For the thesis cases (80 N at 1.0 / 1.2 / 1.4 m/s, 160 N at 1.2 m/s) it solves the step
(warm-started from the seeds, so a few seconds) and prints, in degrees: the swing-knee
peak flexion, the stance-knee peak flexion in the first half of stance, the hip range over
the gait cycle (both legs of the step: one in stance, the other in swing), the ankle
range and the pelvis-tilt range, at the default step length (printed; see
deliversim.tasks.carry.default_step_length). Reference (adult normal walking at a
self-selected speed, Winter 1991 and Perry 1992): swing knee 60-65, stance knee 15-20,
hip range 40-45, ankle range 25-30; pelvis tilt range ~4.
"""

from __future__ import annotations

import argparse

import numpy as np

from deliversim import load_skeleton
from deliversim.tasks.carry import C_DISCOMFORT_CARRY, TOE_OFF, CarrySettings, solve_carry

CASES = [(80.0, 1.0), (80.0, 1.2), (80.0, 1.4), (160.0, 1.2)]
NORMAL = {"swing knee": "60-65", "stance knee": "15-20", "hip range": "40-45", "ankle range": "25-30", "pelvis": "~4"}


def ranges(motion) -> dict[str, float]:
    """Gait figures (deg) of one solved carrying step (right leg in stance, left in swing)."""
    deg = np.degrees(motion.q)
    s = motion.time / motion.duration
    hip = np.concatenate([deg[:, 6], deg[:, 10]])
    ankle = np.concatenate([deg[:, 8], deg[:, 12]])
    return {
        "swing knee": float(deg[s > TOE_OFF, 11].max()),
        "stance knee": float(deg[s <= 0.5, 7].max()),
        "hip range": float(np.ptp(hip)),
        "ankle range": float(np.ptp(ankle)),
        "pelvis": float(np.ptp(deg[:, 2])),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--discomfort", type=float, default=C_DISCOMFORT_CARRY, help="c_j of the carrying step")
    args = ap.parse_args()
    skel = load_skeleton()
    print(f"{'case':<22}" + "".join(f"{k:>13}" for k in NORMAL))
    print(f"{'normal':<22}" + "".join(f"{v:>13}" for v in NORMAL.values()))
    for weight, speed in CASES:
        o = solve_carry(skel, CarrySettings(speed=speed, weight=weight, discomfort=args.discomfort))
        r = ranges(o.motion)
        label = f"{weight:.0f} N {speed} m/s {o.extra['step_length_m']:.2f} m"
        print(f"{label:<22}" + "".join(f"{r[k]:13.0f}" for k in NORMAL))


if __name__ == "__main__":
    main()
