"""Replay every thesis lifting case (chapter 4) in MuJoCo and print one table of the
validator's metrics (deliversim.validate.validate_motion; definitions in
deliversim.validate.metrics).

    .venv/bin/python scripts/validate_thesis_cases.py [--out DIR]

Columns: inverse replay (mj_inverse with the predicted loads, contacts off): tau_rel_err
and the root residual (N or N m); forward replay (contacts on, predicted torques plus the
time-varying LQR): GRF RMSE over body weight per foot and axis, joint tracking RMSE (deg), the
feedback share of the motor torque, upright to the end, the share of steps with the CoP
inside the foot, and how long the open-loop playback (no feedback) stays upright (s).
With --out, each case's validation.json and figures/validation_grf.png go to DIR/<case>/.
Exit status 1 if a case fails to solve or a validator check fails.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from deliversim.model.skeleton import load_skeleton
from deliversim.tasks.lift import SolveFailedError, solve_lift
from deliversim.tasks.settings import THESIS_LIFT_CASES
from deliversim.validate import validate_motion

CASES = THESIS_LIFT_CASES
HEAD = ["case", "tau_rel_err", "root_res", "grf r.y", "grf r.z", "grf l.y", "grf l.z", "track deg", "feedback",
        "upright", "CoP in", "open-loop s", "checks"]


def _row(name: str, rep: dict) -> list[str]:
    inv, fw = rep["overall"]["inverse"], rep["overall"]["forward"]
    grf = fw.get("grf_rmse_bw", {})

    def pct(x):
        return "-" if x is None else f"{100 * x:.2f}%"

    failed = [c["name"] for c in rep["checks"] if not c["passed"]]
    return [name, f"{inv['tau_rel_err']:.1e}", f"{inv['root_residual']:.1e}",
            *(pct(grf.get(s, {}).get(a)) for s in ("r", "l") for a in ("y", "z")),
            f"{fw.get('tracking_rmse_deg', float('nan')):.3f}", pct(fw.get("feedback_share")),
            "yes" if fw["upright"] else f"fell {fw['fall_time_s']:.2f} s", pct(fw.get("cop_inside_share")),
            f"{fw.get('open_loop_upright_s', float('nan')):.2f}", "pass" if not failed else "FAIL " + ",".join(failed)]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="write each case's validation.json and GRF figure under this folder")
    args = ap.parse_args()
    skel = load_skeleton()
    rows, ok = [], True
    for name, s in CASES.items():
        try:
            outcome = solve_lift(skel, s)
        except SolveFailedError as e:
            rows.append([name, f"solve failed: {e.result.status}"] + ["-"] * (len(HEAD) - 2))
            ok = False
            continue
        t = time.perf_counter()
        rep = validate_motion(outcome.motion, out_dir=None if args.out is None else Path(args.out) / name)
        print(f"{name}: validated in {time.perf_counter() - t:.1f} s", flush=True)
        rows.append(_row(name, rep))
        ok = ok and rep["passed"]
    widths = [max(len(r[i]) for r in [HEAD, *rows]) for i in range(len(HEAD))]
    print()
    for r in [HEAD, *rows]:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)))
    print("grf: RMSE of MuJoCo's floor force against the prediction over body weight; feedback: RMS servo "
          "torque / RMS motor torque; CoP in: share of loaded-foot steps with the CoP inside heel..toe")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
