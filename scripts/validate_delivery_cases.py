"""Replay deliveries in MuJoCo with the LQR and print, per phase, upright / vertical GRF
RMSE per foot / feedback share (the targets of issue 16; docs/findings/lqr_replay.md).

    .venv/bin/python scripts/validate_delivery_cases.py [--out DIR]

Cases: the thesis defaults (80 N, 1.2 m/s) and 80 N at 1.0 and 1.4 m/s, 160 N at 1.2 m/s.
Each row: phase, upright through it, GRF z RMSE over body weight (r, l), feedback share
(RMS feedback over RMS motor torque), the smallest feedback scale upright to the phase end,
the open-loop time upright in the phase (s), MuJoCo's root residual RMS (vertical, over body
weight, the reference lowered by the contact offset). With --out, each case's
validation.json goes to DIR/<case>/.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from deliversim.model.skeleton import load_skeleton
from deliversim.tasks.deliver import DeliverySettings, solve_delivery
from deliversim.validate import validate_motion

CASES = {
    "80N_1.2mps (defaults)": DeliverySettings(),
    "80N_1.0mps": DeliverySettings(speed=1.0),
    "80N_1.4mps": DeliverySettings(speed=1.4),
    "160N_1.2mps": DeliverySettings(weight=160.0),
}


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="folder for each case's validation.json")
    args = ap.parse_args()
    skel = load_skeleton()
    print("| case | phase | upright | GRF z RMSE r | GRF z RMSE l | feedback | min scale | open loop s | root z |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, settings in CASES.items():
        rep = validate_motion(solve_delivery(skel, settings).dense_motion())  # what a run writes
        if args.out:
            (Path(args.out) / name).mkdir(parents=True, exist_ok=True)
            (Path(args.out) / name / "validation.json").write_text(json.dumps(rep, indent=2))
        for phase, w in rep["phases"].items():
            f, grf = w["forward"], w["forward"].get("grf_rmse_bw", {})
            z = [_pct(grf[s]["z"]) if grf else "-" for s in ("r", "l")]
            scale = f.get("min_feedback_scale")
            root = w["contact"]["root_residual_rms_bw"]["global_z_N"]
            print(f"| {name} | {phase} | {'yes' if f['upright'] else 'no'} | {z[0]} | {z[1]} | "
                  f"{_pct(f.get('feedback_share'))} | {'-' if scale is None else f'{scale:.3g}'} | "
                  f"{f.get('open_loop_upright_s', 0):.2f} | {_pct(root)} |")
        tm = rep["timing"]
        print(f"| {name} | (timing) | offset {1e3 * rep['settings']['contact_offset_m']:.2f} mm | gains "
              f"{tm['gains_s']:.2f} s | sim {tm['forward_s']:.2f} s | {tm['forward_realtime_factor']:.1f}x | | | |")


if __name__ == "__main__":
    main()
