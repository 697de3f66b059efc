"""The predicted carrying step against published normal walking, on the dense output.

    .venv/bin/python scripts/gait_kinematics.py [--discomfort C_J] [--landing flat|heel] [--join heel_strike|mid_stance]
        [--rocker-end S] [--rates W] [--passive] [--force-velocity] [--acceleration W] [--tendon K] [--biarticular]

The last seven select the model: the heel roll-down's end (CarrySettings.rocker_end), the
force- and torque-rate weights (Numerics.force_rate, torque_rate), the passive joint
moments (Numerics.passive_moments), the force-velocity strength (Numerics.force_velocity),
the joint accelerations' weight (Numerics.joint_acceleration), the Achilles tendons'
stiffness (Numerics.ankle_tendon, N m/rad) and the two-joint muscles (Numerics.biarticular);
the most human step found is `--landing heel
--rocker-end 0.3 --rates 1e-4 --passive --acceleration 0.01 --tendon 600`
(docs/findings/carrying.md, "An elastic Achilles tendon").

For the thesis cases (80 N at 1.0 / 1.2 / 1.4 m/s, 160 N at 1.2 m/s) it solves the step
(warm-started from the seeds) and evaluates it at 1 kHz from the solution
(deliversim.tasks.dense). It prints, per case: the stance knee's peak flexion in loading
(first half of stance), the swing knee's peak, the hip and ankle ranges over the gait
cycle (both legs of the step), the pelvis-tilt range (deg); the peak joint speeds of the
knee, hip and ankle (rad/s); the stance foot's vertical GRF peaks and trough in body-plus-
box weights, and how many local extrema of more than 5 % of that weight it has in stance
(a double hump has three). Normal walking (adults, self-selected speed; Winter 1991,
Perry 1992; GRF: Winter 1991, Fig. 4.11): stance knee 15-20, swing knee 60-65, hip range
40-45, ankle range 25-30, pelvis ~4 deg; knee <= 6-7, hip <= 3-4, ankle <= 4-5 rad/s;
vertical GRF peaks 1.1-1.2 weights, trough ~0.7.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from deliversim import load_skeleton
from deliversim.tasks.carry import (
    C_DISCOMFORT_CARRY,
    HEEL_ROCKER_END,
    JOINS,
    LANDINGS,
    TOE_OFF,
    CarrySettings,
    carry_numerics,
)
from deliversim.tasks.carry_midstance import HALF, STANCE_LIFT_OFF, solve_step
from deliversim.tasks.dense import evaluate_phase, uniform_times

CASES = [(80.0, 1.0), (80.0, 1.2), (80.0, 1.4), (160.0, 1.2)]
NORMAL = {
    "stance knee": "15-20",
    "swing knee": "60-65",
    "hip range": "40-45",
    "ankle range": "25-30",
    "pelvis": "~4",
    "knee rad/s": "<=6-7",
    "hip rad/s": "<=3-4",
    "ankle rad/s": "<=4-5",
    "GRF peak 1": "1.1-1.2",
    "GRF trough": "~0.7",
    "GRF peak 2": "1.1-1.2",
    "GRF extrema": "3",
}


def _extrema(x: np.ndarray, tol: float) -> list[int]:
    """Indices of the alternating local maxima and minima of x that stand out from their
    neighbours by more than tol (hysteresis)."""
    ext, trend, k = [], 0, 0
    for i in range(1, len(x)):
        if trend == 0:
            if abs(x[i] - x[0]) > tol:
                trend, k = (1 if x[i] > x[0] else -1), i
        elif trend * (x[i] - x[k]) >= 0:
            k = i
        elif trend * (x[k] - x[i]) > tol:
            ext.append(k)
            trend, k = -trend, i
    return ext


def gait_table(skel, outcome) -> dict[str, float]:
    """Figures of one solved carrying step, over one stance of the leg that lands: for a
    step joined at heel strike the right leg's (this step and the mirrored next one until
    toe-off), for one joined at mid-stance the left leg's (from its landing at s = 0.5 to
    the mirrored next step's lift-off)."""
    r = outcome.result
    m = evaluate_phase(outcome, uniform_times(r.duration, 1000.0))
    s = m.time / r.duration
    deg = np.degrees(m.q)
    weight = (skel.total_mass + outcome.params["box_mass"]) * skel.gravity
    fz_r = m.f_contact[:, 1:6:2].sum(axis=1) / weight
    fz_l = m.f_contact[:, 7:12:2].sum(axis=1) / weight
    if outcome.extra.get("join") == "mid_stance":
        # The left leg lands at HALF; in the next step (mirrored) it is the right one until lift-off.
        land, rest = s >= HALF, (s > 0) & (s <= STANCE_LIFT_OFF)
        stance = np.concatenate([fz_l[land], fz_r[rest]])
        stance_knee = np.concatenate([deg[land, 11], deg[rest, 7]])
        swing_knee = np.concatenate([deg[s < HALF, 11], deg[s > STANCE_LIFT_OFF, 7]])
    else:
        # The right foot's stance: this step (s in [0, 1]) and the next (mirrored: the left
        # foot's figures of this step) until toe-off at s = TOE_OFF.
        stance = np.concatenate([fz_r, fz_l[s <= TOE_OFF]])
        stance_knee = np.concatenate([deg[:, 7], deg[s <= TOE_OFF, 11]])
        swing_knee = deg[s > TOE_OFF, 11]
    n1 = len(stance) // 2  # the peaks: one in each half of stance, the trough between them
    i1 = int(np.argmax(stance[:n1]))
    i2 = n1 + int(np.argmax(stance[n1:]))
    return {
        "stance knee": float(stance_knee[:n1].max()),
        "swing knee": float(swing_knee.max()),
        "hip range": float(np.ptp(np.concatenate([deg[:, 6], deg[:, 10]]))),
        "ankle range": float(np.ptp(np.concatenate([deg[:, 8], deg[:, 12]]))),
        "pelvis": float(np.ptp(deg[:, 2])),
        "knee rad/s": float(np.abs(m.qd[:, [7, 11]]).max()),
        "hip rad/s": float(np.abs(m.qd[:, [6, 10]]).max()),
        "ankle rad/s": float(np.abs(m.qd[:, [8, 12]]).max()),
        "GRF peak 1": float(stance[i1]),
        "GRF trough": float(stance[i1 : i2 + 1].min()),
        "GRF peak 2": float(stance[i2]),
        "GRF extrema": float(len(_extrema(stance, 0.05))),
    }


def _digits(key: str) -> int:
    return 1 if "rad/s" in key else 2 if key.startswith("GRF") and key != "GRF extrema" else 0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--discomfort", type=float, default=C_DISCOMFORT_CARRY, help="c_j of the carrying step")
    ap.add_argument("--landing", choices=LANDINGS, default="flat", help="touch-down: flat (thesis) or on the heel")
    ap.add_argument("--join", choices=JOINS, default="heel_strike", help="steps joined at heel strike or mid-stance")
    ap.add_argument("--rocker-end", type=float, default=HEEL_ROCKER_END, help="with --landing heel: foot flat by S")
    ap.add_argument("--rates", type=float, default=None, metavar="W", help="force- and torque-rate weights")
    ap.add_argument("--passive", action="store_true", help="passive joint moments (Riener & Edrich 1999)")
    ap.add_argument("--force-velocity", action="store_true", help="the effort against the force-velocity strength")
    ap.add_argument("--acceleration", type=float, default=0.0, metavar="W", help="the joint accelerations' weight")
    ap.add_argument("--tendon", type=float, default=0.0, metavar="K", help="Achilles tendon stiffness, N m/rad")
    ap.add_argument("--biarticular", action="store_true", help="two-joint muscles in the effort")
    args = ap.parse_args()
    num = replace(carry_numerics(), passive_moments=args.passive, force_velocity=args.force_velocity,
                  joint_acceleration=args.acceleration, ankle_tendon=args.tendon,
                  biarticular=args.biarticular)
    if args.rates is not None:
        num = replace(num, force_rate=args.rates, torque_rate=args.rates)
    skel = load_skeleton()
    width = 12
    print(f"{'case':<24}" + "".join(f"{k:>{width}}" for k in NORMAL))
    print(f"{'normal walking':<24}" + "".join(f"{v:>{width}}" for v in NORMAL.values()))
    for weight, speed in CASES:
        settings = CarrySettings(speed=speed, weight=weight, discomfort=args.discomfort, landing=args.landing,
                                 join=args.join, rocker_end=args.rocker_end, numerics=num)
        o = solve_step(skel, settings)
        t = gait_table(skel, o)
        label = f"{weight:.0f} N {speed} m/s {o.extra['step_length_m']:.2f} m"
        cells = "".join(f"{t[k]:{width}.{_digits(k)}f}" for k in NORMAL)
        print(f"{label:<24}" + cells)


if __name__ == "__main__":
    main()
