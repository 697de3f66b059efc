"""The carrying step under model variants, against the thesis's model (issue 15, item 4).

    .venv/bin/python scripts/gait_variants.py [VARIANT ...]

VARIANT is 'thesis' (the default model) or '+'-joined changes: 'passive' (Riener & Edrich's
passive moments, Numerics.passive_moments), 'ankleDEG' (dorsiflexion limit DEG instead of
20), 'heelS' (heel-off at fraction S of the step instead of tasks.carry.HEEL_OFF), 'toeS' (the
trailing foot's toe-off at S instead of tasks.carry.TOE_OFF),
'bi' (two-joint muscles in the effort, Numerics.biarticular), 'tiprollS' (the
trailing foot rolls off its toes' tip over the last S of the step before toe-off,
CarrySettings.toe_roll),
'fv' (the effort against the force-velocity strength, Numerics.force_velocity), 'accW'
(the joint accelerations in the cost with weight W, Numerics.joint_acceleration),
'tendonK' (the Achilles tendons' elastic moment in stance, K N m/rad, Numerics.ankle_tendon), 'nearM'
(the clearance a swing foot must reach within one knot interval of lift-off and
touch-down, M metres instead of tasks.gait.NEAR_EVENT_CLEARANCE),
'heellanding' (CarrySettings.landing = 'heel': touch-down on the heel, toes up), 'rockerS'
(a heel landing rolls down to the flat foot by fraction S of the step instead of
tasks.carry.HEEL_ROCKER_END; CarrySettings.rocker_end), 'ratesW' (the force-rate and torque-rate weights W instead
of tasks.carry.FORCE_RATE and TORQUE_RATE). Each is solved for --weight N at --speed m/s
(80 N at 1.2 m/s) from the stored seed, and again after a detour through a straight stance
knee (capped at 20 deg, then released; --no-detour skips it), and printed as the gait table
of scripts/gait_kinematics.py with the objective and effort. Results:
docs/findings/carrying.md, "The crouch", and "The smoothing terms and the heel rocker".
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from deliversim import load_skeleton  # noqa: E402
from deliversim.tasks import carry, gait  # noqa: E402
from deliversim.tasks.gait_measures import NORMAL, gait_table  # noqa: E402
from deliversim.tasks.lift import PhaseOutcome  # noqa: E402
from gait_kinematics import _digits  # noqa: E402


def _variant(base, numerics, name: str):
    """(skeleton, numerics, heel landing, rocker end, toe roll) of a variant; sets carry.HEEL_OFF as a
    side effect."""
    skel, carry.HEEL_OFF, carry.TOE_OFF, rocker, heel = base, HEEL_OFF, TOE_OFF, carry.HEEL_ROCKER_END, False
    toe_roll = 0.0
    gait.NEAR_EVENT_CLEARANCE = NEAR_EVENT_CLEARANCE
    for change in name.split("+"):
        if change.startswith("rates"):
            w = float(change[5:])
            numerics = dataclasses.replace(numerics, force_rate=w, torque_rate=w)
        elif change.startswith("rocker"):
            rocker = float(change[6:])
        elif change.startswith("near"):
            gait.NEAR_EVENT_CLEARANCE = float(change[4:])
        elif change.startswith("acc"):
            numerics = dataclasses.replace(numerics, joint_acceleration=float(change[3:]))
        elif change.startswith("tendon"):
            numerics = dataclasses.replace(numerics, ankle_tendon=float(change[6:]))
        elif change == "passive":
            numerics = dataclasses.replace(numerics, passive_moments=True)
        elif change.startswith("tiproll"):
            toe_roll = float(change[7:])
        elif change == "bi":
            numerics = dataclasses.replace(numerics, biarticular=True)
        elif change == "fv":
            numerics = dataclasses.replace(numerics, force_velocity=True)
        elif change.startswith("ankle"):
            lower = base.q_lower.copy()
            lower[[8, 12]] = -np.radians(float(change[5:]))
            skel = dataclasses.replace(base, q_lower=lower)
        elif change == "heellanding":
            heel = True
        elif change.startswith("heel"):
            carry.HEEL_OFF = float(change[4:])
        elif change.startswith("toe"):
            carry.TOE_OFF = float(change[3:])
        elif change != "thesis":
            raise SystemExit(f"gait_variants: unknown change {change!r}")
    carry.carry_problem.cache_clear()
    return skel, numerics, heel, rocker, toe_roll


HEEL_OFF, TOE_OFF = carry.HEEL_OFF, carry.TOE_OFF
NEAR_EVENT_CLEARANCE = gait.NEAR_EVENT_CLEARANCE


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default = ["thesis", "passive", "ankle35", "heel0.5", "passive+ankle35+heel0.5"]
    ap.add_argument("variants", nargs="*", default=default)
    ap.add_argument("--speed", type=float, default=1.2)
    ap.add_argument("--weight", type=float, default=80.0)
    ap.add_argument("--no-detour", action="store_true", help="only the start from the seed")
    args = ap.parse_args()
    base = load_skeleton()
    settings = carry.CarrySettings.for_model("thesis", speed=args.speed, weight=args.weight)
    seed = carry.solve_carry(base, settings)
    keys = ("stance knee", "swing knee", "hip range", "ankle range", "knee rad/s", "hip rad/s", "ankle rad/s",
            "GRF peak 1", "GRF trough", "GRF peak 2")
    print(f"{'variant, start':<44}{'objective':>10}{'effort':>8}" + "".join(f"{k:>12}" for k in keys))
    print(f"{'normal walking':<62}" + "".join(f"{NORMAL[k]:>12}" for k in keys))
    for name in args.variants:
        skel, numerics, heel, rocker, toe_roll = _variant(base, settings.numerics, name)
        pb = carry.carry_problem(skel, numerics, heel, rocker, toe_roll)
        starts = [("seed", (carry.NO_CAP,)), ("via 20 deg knee", (np.radians(20.0), carry.NO_CAP))]
        for start, caps in starts[: 1 if args.no_detour else 2]:
            params, x, label = dict(seed.params), seed.result.x, f"{name}, {start}"
            for cap in caps:
                r = pb.solve(params | {"stance_knee_cap": cap}, x)
                if cap != carry.NO_CAP and not r.success:
                    label += " (capped: failed)"
                x = r.x if r.success else x
            if not r.success:
                print(f"{label:<44}  failed: {r.status}")
                continue
            o = PhaseOutcome(carry.to_walking_motion(skel, r, params["box_mass"], "carry"), r, 0.0, "carry", pb, params)
            t = gait_table(skel, o)
            cells = "".join(f"{t[k]:12.{_digits(k)}f}" for k in keys)
            print(f"{label:<44}{r.objective:>10.4f}{r.effort:>8.4f}" + cells, flush=True)


if __name__ == "__main__":
    main()
