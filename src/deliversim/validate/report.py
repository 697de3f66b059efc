"""validation.json and the GRF figure: the MuJoCo check of one predicted motion.

validation.json (all numbers SI; see deliversim.validate.metrics for each metric):

    motion     samples, duration_s, phases, body_mass_kg, body_weight_N, box_mass_kg
    settings   integrator, timestep, LQR (grid, cost), contact offset, settle, fall band, CoP margin
    overall    {"inverse": {...}, "contact": {...}, "forward": {...}} over the whole motion
    phases     {name: {"t_start", "t_end", "inverse", "contact", "forward"}}; forward holds
               "min_feedback_scale": the smallest tested scale of the LQR feedback (0..1)
               that stays upright to the window's end (None: not even 1); the bisection
               (FEEDBACK_BISECTIONS halvings) aims at the last phase end that full
               feedback reaches upright
    checks     [{"name", "value", "limit", "passed"}]: the acceptance limits, per phase
               (upright, vertical GRF RMSE per foot, feedback share) and overall (inverse)
    passed     all checks passed
    timing     wall seconds of the gains, each replay, the bisection; replay speed (gains +
               simulation) as a multiple of real time

Files are written whole or not at all: everything is computed first, then each file goes
to a temporary name in its folder and is renamed over the old one.
"""

from __future__ import annotations

import csv
import io
import json
import os
import time
from pathlib import Path

import numpy as np

from deliversim.model.skeleton import ACTUATED_DOFS, SIDES, load_skeleton
from deliversim.motion.io import read_trajectory_csv
from deliversim.motion.motion import Motion
from deliversim.validate import lqr
from deliversim.validate import replay_forward as rf
from deliversim.validate.metrics import COP_MARGIN_M, contact_metrics, forward_metrics, inverse_metrics
from deliversim.validate.replay_forward import ForwardReplay, forward_replay, twin_for_replay
from deliversim.validate.replay_inverse import inverse_replay
from deliversim.viz.style import save_png

SCHEMA = "deliversim.validation/1"
TRAJECTORY = "trajectory.csv"
VALIDATION = "validation.json"
FIGURE = "figures/validation_grf.png"
LIMITS = {  # the acceptance limits of the validator (the numbers), on the whole motion
    "inverse.tau_rel_err": 1e-6,
    "inverse.root_residual": 1e-6,
}
PHASE_LIMITS = {  # and in every phase
    "forward.grf_rmse_bw.r.z": 0.10,
    "forward.grf_rmse_bw.l.z": 0.10,
    "forward.feedback_share": 0.20,
}
FEEDBACK_BISECTIONS = 6  # halvings of the feedback scale interval (resolution 1/64)


class ValidationInputError(ValueError):
    """The motion or run folder cannot be validated; the message says why and what is needed."""


def check_motion(motion: Motion) -> None:
    """Raise ValidationInputError unless the motion can be replayed."""
    t = np.asarray(motion.time, dtype=float)
    if len(t) < 2:
        raise ValidationInputError(f"a motion needs at least 2 samples to replay, got {len(t)}")
    if not np.all(np.diff(t) > 0):
        raise ValidationInputError("sample times must increase strictly")
    for name in ("time", "q", "qd", "qdd", "tau", "f_contact", "box_mass"):
        if not np.all(np.isfinite(getattr(motion, name))):
            raise ValidationInputError(f"{name} holds NaN or infinite values; all samples must be finite")
    if np.any(motion.box_mass < 0):
        raise ValidationInputError("box_mass must be >= 0 kg")


def _phase_windows(motion: Motion) -> dict[str, tuple[slice, float, float]]:
    out = {}
    for name in motion.phases:
        sl = motion.phase_slice(name)
        out[name] = (sl, float(motion.time[sl.start]), float(motion.time[sl.stop - 1]))
    return out


def _get(d: dict, dotted: str):
    for k in dotted.split("."):
        d = d[k]
    return d


def _check(name: str, value, limit) -> dict:
    if limit is True:
        return {"name": name, "value": value, "limit": True, "passed": bool(value)}
    return {"name": name, "value": value, "limit": limit, "passed": value is not None and bool(value <= limit)}


def _value(d: dict, dotted: str):
    try:
        return _get(d, dotted)
    except (KeyError, TypeError):
        return None


def _checks(overall: dict, phases: dict) -> list[dict]:
    out = [_check("forward.upright", overall["forward"]["upright"], True)]
    out += [_check(name, _value(overall, name), limit) for name, limit in LIMITS.items()]
    for p, w in phases.items():
        out.append(_check(f"{p}.forward.upright", w["forward"]["upright"], True))
        out += [_check(f"{p}.{name}", _value(w, name), limit) for name, limit in PHASE_LIMITS.items()]
    return out


def failed_checks(report: dict) -> list[str]:
    """Names of the checks of a validation report that failed."""
    return [c["name"] for c in report["checks"] if not c["passed"]]


def _settings(fw: ForwardReplay, dt: float) -> dict:
    g = fw.gains
    return {
        "integrator": "discrete",
        "timestep_s": dt,
        "feedback": {
            "rule": "time-varying LQR (mjd_transitionFD at each sample, finite-horizon Riccati); "
                    "see deliversim.validate.lqr",
            "grid_s": lqr.LQR_STEP_S,
            "R": "diag(1 / tau_max^2), tau_max from the ctrlrange",
            "Q_tolerances": {"com_vs_support_m": lqr.COM_SUPPORT_M, "com_rate_mps": lqr.COM_RATE_MPS,
                             "trunk_pitch_rad": lqr.PITCH_RAD, "coordinates_rad_or_m": lqr.JOINT_RAD,
                             "velocities": lqr.RATE_RADPS},
            "fd_eps": lqr.FD_EPS,
            "gain_max_abs": float(np.abs(g.K).max()),
        },
        "contact_offset_m": g.offset_m,
        "settle_s": rf.SETTLE_S,
        "start_offset": {  # settled start minus the lowered q0
            "global_y_m": float(fw.start_offset[0]),
            "global_z_m": float(fw.start_offset[1]),
            "global_rot_deg": float(np.degrees(fw.start_offset[2])),
            "joint_max_deg": float(np.degrees(np.abs(fw.start_offset[list(ACTUATED_DOFS)]).max())),
        },
        "fall_height_band_m": rf.FALL_HEIGHT_M,
        "fall_pitch_band_rad": rf.FALL_PITCH_RAD,
        "cop_margin_m": COP_MARGIN_M,
        "loaded_fraction_of_body_weight": rf.LOADED_FRACTION,
        "ctrl_limits": "off during the replay; exceedance reported",
    }


def _feedback_scaling(motion: Motion, gains, twin, fw: ForwardReplay, ol: ForwardReplay | None,
                      ends: list[float]) -> tuple[list[float | None], float]:
    """Smallest tested feedback scale upright to each time in ends (s); and the wall time (s)."""
    t = time.perf_counter()

    def reach(r: ForwardReplay) -> float:
        return r.fall_time if r.fall_time is not None else float(motion.time[-1]) + 1.0

    tried = {1.0: reach(fw)}
    if ol is not None:
        tried[0.0] = reach(ol)
    lo, hi = 0.0, 1.0
    target = max((e for e in ends if tried[1.0] > e + 1e-9), default=None)  # as far as s = 1 stays up
    if target is not None and tried.get(0.0, -1.0) <= target:
        for _ in range(FEEDBACK_BISECTIONS):
            mid = 0.5 * (lo + hi)
            tried[mid] = reach(forward_replay(motion, feedback=mid, gains=gains, stop_when_fallen=True, twin=twin))
            lo, hi = (lo, mid) if tried[mid] > target + 1e-9 else (mid, hi)
    out = [min((s for s, r in tried.items() if r > e + 1e-9), default=None) for e in ends]
    return out, time.perf_counter() - t


def run_validation(motion: Motion, open_loop: bool = True) -> tuple[dict, ForwardReplay, ForwardReplay | None]:
    """Both replays and the report dict (nothing written); also the replays, for figures."""
    check_motion(motion)
    t = time.perf_counter()
    inv = inverse_replay(motion)
    t_inv = time.perf_counter() - t
    twin = twin_for_replay(motion)
    gains = lqr.lqr_gains(*twin, motion)
    root = lqr.root_residual(*twin, motion, gains.offset_m)
    fw = forward_replay(motion, gains=gains, twin=twin)
    ol = forward_replay(motion, feedback=0.0, gains=gains, stop_when_fallen=True, twin=twin) if open_loop else None
    skel = motion.skeleton
    dt = float(fw.time[1] - fw.time[0]) if len(fw.time) > 1 else 0.0
    t0, t1 = float(motion.time[0]), float(motion.time[-1])
    windows = _phase_windows(motion)
    scales, t_scale = _feedback_scaling(motion, gains, twin, fw, ol, [t1] + [b for _, _, b in windows.values()])
    overall = {"inverse": inverse_metrics(inv, motion, slice(None)),
               "contact": contact_metrics(root, gains.contact_agreement, motion, slice(None)),
               "forward": forward_metrics(fw, ol, motion, t0, t1)}
    overall["forward"].update({"fall_time_s": fw.fall_time, "diverged": fw.diverged,
                               "open_loop_fall_time_s": None if ol is None else ol.fall_time,
                               "min_feedback_scale": scales[0],
                               "mujoco_warnings": list(fw.warnings)})
    phases = {}
    for (name, (sl, a, b)), scale in zip(windows.items(), scales[1:], strict=True):
        phases[name] = {"t_start": a, "t_end": b, "inverse": inverse_metrics(inv, motion, sl),
                        "contact": contact_metrics(root, gains.contact_agreement, motion, sl),
                        "forward": {**forward_metrics(fw, ol, motion, a, b), "min_feedback_scale": scale}}
    checks = _checks(overall, phases)
    report = {
        "schema": SCHEMA,
        "motion": {
            "samples": len(motion.time), "duration_s": motion.duration, "phases": motion.phases,
            "body_mass_kg": skel.total_mass, "body_weight_N": skel.total_mass * skel.gravity,
            "box_mass_kg": {"min": float(motion.box_mass.min()), "max": float(motion.box_mass.max())},
        },
        "settings": _settings(fw, dt),
        "overall": overall,
        "phases": phases,
        "checks": checks,
        "passed": all(c["passed"] for c in checks),
        "timing": {
            "inverse_s": t_inv, "gains_s": gains.wall_s, "gains_linearise_s": gains.linearise_s,
            "gains_riccati_s": gains.riccati_s, "forward_s": fw.wall_s,
            "open_loop_s": None if ol is None else ol.wall_s, "feedback_scaling_s": t_scale,
            "forward_realtime_factor": (fw.end_time - t0) / (fw.wall_s + gains.wall_s),
        },
    }
    return report, fw, ol


def validate_motion(motion: Motion, out_dir: str | Path | None = None, open_loop: bool = True) -> dict:
    """Validate a predicted motion in MuJoCo; return the validation.json dict.

    With out_dir, also write out_dir/validation.json and out_dir/figures/validation_grf.png
    (whole files; other files in out_dir are left alone). Raises ValidationInputError for
    a motion that cannot be replayed (too few samples, non-increasing times, NaN values)
    or an out_dir that cannot be written.
    """
    report, fw, ol = run_validation(motion, open_loop=open_loop)
    if out_dir is not None:
        png = grf_figure_png(motion, fw, ol, report)
        try:
            _write_files(Path(out_dir), {VALIDATION: (json.dumps(report, indent=2) + "\n").encode(), FIGURE: png})
        except OSError as e:
            raise ValidationInputError(f"cannot write into {out_dir}: {e.strerror or e}") from None
    return report


def read_run_dir(run_dir: str | Path) -> Motion:
    """The Motion of a run folder's trajectory.csv, or ValidationInputError saying what is wrong."""
    run = Path(run_dir)
    if not run.is_dir():
        raise ValidationInputError(f"run folder {run} does not exist (give a folder holding {TRAJECTORY})")
    path = run / TRAJECTORY
    if not path.is_file():
        raise ValidationInputError(f"{run} holds no {TRAJECTORY} (give the output folder of a deliversim run)")
    from deliversim.model.body import read_body

    try:
        skel = read_body(run) or load_skeleton()
    except (ValueError, KeyError, OSError) as e:
        first = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ValidationInputError(f"{run}: unreadable body data ({first})") from None
    try:
        motion = read_trajectory_csv(path, skel)
    except (ValueError, TypeError, KeyError, csv.Error, UnicodeDecodeError) as e:
        first = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ValidationInputError(f"{path}: malformed trajectory ({first})") from None
    try:
        check_motion(motion)
    except ValidationInputError as e:
        raise ValidationInputError(f"{path}: {e}") from None
    return motion


def validate_run_dir(run_dir: str | Path) -> dict:
    """Validate a run folder's trajectory.csv; write validation.json and figures/validation_grf.png."""
    motion = read_run_dir(run_dir)
    return validate_motion(motion, out_dir=run_dir)


def _write_files(out: Path, files: dict[str, bytes]) -> None:
    """Write each relative path under out through a temporary name, then rename all."""
    tmps = []
    try:
        for rel, data in files.items():
            dest = out / rel
            dest.parent.mkdir(parents=True, exist_ok=True)
            tmp = dest.with_name(f".{dest.name}.tmp")
            tmp.write_bytes(data)
            tmps.append((tmp, dest))
        for tmp, dest in tmps:
            os.replace(tmp, dest)
    finally:
        for tmp, _ in tmps:
            tmp.unlink(missing_ok=True)


def grf_figure_png(motion: Motion, fw: ForwardReplay, ol: ForwardReplay | None, report: dict) -> bytes:
    """PNG bytes: MuJoCo's floor force (y, z per foot) over the predicted one, phases marked."""
    from matplotlib.figure import Figure

    from deliversim.viz.figures import fixed_margins

    fig = Figure(figsize=(11, 6.5), dpi=110)
    axes = fig.subplots(2, 2, sharex=True)
    fixed_margins(fig, left=0.9, right=0.15, top=0.75, bottom=0.5, hspace=0.45, wspace=0.9)
    fwd = report["overall"]["forward"]
    bounds = [(name, w["t_start"]) for name, w in report["phases"].items()]
    for f, side in enumerate(SIDES):
        for i, axis in enumerate(("y", "z")):
            ax = axes[0 if axis == "z" else 1, f]
            ax.plot(motion.time, motion.grf()[side][:, i], color="black", lw=2.2, ls="--", label="prediction")
            up = fw.time < (fw.fall_time if fw.fall_time is not None else np.inf)  # a fallen body's forces: off
            ax.plot(fw.time[up], fw.grf[up, f, i], color="C0", lw=0.9, label="MuJoCo, torques + LQR")
            if ol is not None:
                ax.plot(ol.time, ol.grf[:, f, i], color="0.6", lw=0.7, label="MuJoCo, open loop")
            for k, (name, t0) in enumerate(bounds):
                if k:
                    ax.axvline(t0, color="0.4", ls=":", lw=1)
                if axis == "z":
                    ax.text(t0, 1.0, f" {name}", transform=ax.get_xaxis_transform(), va="top", fontsize=8,
                            color="0.3")
            if fw.fall_time is not None:
                ax.axvline(fw.fall_time, color="red", lw=1.2, label="fallen")
            rmse = fwd.get("grf_rmse_bw", {}).get(side, {}).get(axis)
            foot = "right" if side == "r" else "left"
            label = "vertical" if axis == "z" else "horizontal (forward)"
            extra = f", RMSE {100 * rmse:.2f} % BW" if rmse is not None else ""
            ax.set_title(f"{foot} foot, {label}{extra}", fontsize=10, y=1.0)
            ax.set_ylabel(f"GRF {axis} (N)")
            pred = motion.grf()[side][:, i]
            span = max(float(np.ptp(pred)), 0.2 * motion.skeleton.total_mass * motion.skeleton.gravity)
            ax.set_ylim(pred.min() - 0.5 * span, pred.max() + 0.5 * span)  # spikes are clipped
            ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8, loc="lower left")
    state = "upright" if fwd["upright"] else f"fell at {fwd['fall_time_s']:.2f} s"
    fig.suptitle(f"MuJoCo forward replay against the prediction: {state}; feedback share "
                 f"{100 * (fwd.get('feedback_share') or 0):.1f} %; open loop upright "
                 f"{fwd.get('open_loop_upright_s', float('nan')):.2f} s", fontsize=11)
    buf = io.BytesIO()
    save_png(fig, buf)
    return buf.getvalue()


def summary_lines(report: dict) -> list[str]:
    """A short human-readable summary of a validation report."""
    inv, fwd = report["overall"]["inverse"], report["overall"]["forward"]
    grf = fwd.get("grf_rmse_bw", {})
    lines = [
        f"inverse: tau_rel_err {inv['tau_rel_err']:.2e}, root residual {inv['root_residual']:.2e} N (N m)",
        "forward: " + ("upright" if fwd["upright"] else f"FELL at {fwd['fall_time_s']:.3f} s")
        + f", open loop upright {fwd.get('open_loop_upright_s', float('nan')):.2f} s",
    ]
    if grf:
        lines.append("  GRF RMSE / BW: " + ", ".join(
            f"{s} {a} {100 * grf[s][a]:.2f} %" for s in SIDES for a in ("y", "z")))
        lines.append(f"  tracking {fwd['tracking_rmse_deg']:.3f} deg, feedback share "
                     f"{100 * fwd['feedback_share']:.1f} %, CoP inside {100 * (fwd['cop_inside_share'] or 0):.1f} %")
    scale = fwd.get("min_feedback_scale")
    lines.append(f"  contact offset {1000 * report['settings']['contact_offset_m']:.2f} mm; smallest feedback scale "
                 f"upright: {'none' if scale is None else f'{scale:.3g}'}")
    for name, w in report["phases"].items():
        f = w["forward"]
        g = f.get("grf_rmse_bw", {})
        z = ", ".join(f"{s} {100 * g[s]['z']:.1f} %" for s in SIDES) if g else "n/a"
        share = f.get("feedback_share")
        lines.append(f"  {name}: {'upright' if f['upright'] else 'FELL'}, GRF z RMSE {z}, feedback "
                     f"{'n/a' if share is None else f'{100 * share:.1f} %'}")
    tm = report["timing"]
    lines.append(f"  forward replay {tm['forward_realtime_factor']:.1f} x real time (gains {tm['gains_s']:.3f} s, "
                 f"simulation {tm['forward_s']:.3f} s)")
    bad = failed_checks(report)
    lines.append("checks: all passed" if not bad else "checks FAILED: " + ", ".join(bad))
    return lines
