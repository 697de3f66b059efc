"""Validation metrics over a time window (the whole motion or one phase).

Inverse replay, per sample: tau_rel_err (max joint torque error over the window's largest
|tau_pred|, at least TAU_SCALE_FLOOR_NM), tau_abs_err_Nm (N m, and per joint),
root_residual (MuJoCo's force on the unactuated DOFs against the prediction's own: N, N,
N m; per DOF), prediction_root_residual_bw (the prediction's largest root force over body
weight: zero at the optimisation's samples, small between them).

Forward replay, per 1 ms step up to a fall: grf_rmse_bw (MuJoCo's floor force against the
predicted, per foot and axis, over body weight without the box), tracking_rmse_deg (11
actuated joints, and per joint), feedback_share (RMS feedback / RMS motor torque; per joint
RMS and peak in feedback_share_per_joint), upright, cop_inside_share, cop_rmse_m,
open_loop_upright_s, torque_limit_exceed_share and max_torque_limit_ratio (> 1 exceeds).
MuJoCo's soft contacts, per sample (the reference lowered by the contact offset):
root_residual_rms_bw / _max_bw (mj_inverse's root force with contacts on, over body
weight) and contact_agreement (MuJoCo's contacts against the prediction's loaded set).

What each measures and its acceptance limit: docs/validation.md.
"""

from __future__ import annotations

import numpy as np

from deliversim.model.skeleton import ACTUATED_DOFS, DOF_NAMES, ROOT_DOFS, SIDES
from deliversim.motion.motion import Motion
from deliversim.validate.replay_forward import ForwardReplay
from deliversim.validate.replay_inverse import InverseReplay

TAU_SCALE_FLOOR_NM = 1.0  # N m, smallest torque scale for the relative error
COP_MARGIN_M = 0.005  # m, a CoP this close to the heel or toe end counts as on the edge
AXES = ("y", "z")
_ACT_NAMES = [DOF_NAMES[i] for i in ACTUATED_DOFS]
_ROOT_KEYS = ("global_y_N", "global_z_N", "global_rot_Nm")


def _f(x) -> float | None:
    x = float(x)
    return x if np.isfinite(x) else None


def inverse_metrics(inv: InverseReplay, motion: Motion, sl: slice) -> dict:
    """Metrics of the module docstring for the samples ``sl`` of ``motion``."""
    act = list(ACTUATED_DOFS)
    err = np.abs(inv.tau[sl, act] - motion.tau[sl, act])
    scale = max(float(np.max(np.abs(motion.tau[sl, act]))), TAU_SCALE_FLOOR_NM)
    root_dofs = list(ROOT_DOFS)
    # MuJoCo's root residual against the prediction's own (zero at the optimisation's
    # samples, small between them: tasks/dense.py), and the prediction's over body weight.
    root = np.abs(inv.tau[sl][:, root_dofs] - motion.tau[sl][:, root_dofs])
    weight = motion.skeleton.total_mass * motion.skeleton.gravity
    return {
        "tau_rel_err": float(err.max() / scale),
        "tau_abs_err_Nm": float(err.max()),
        "tau_abs_err_per_joint_Nm": dict(zip(_ACT_NAMES, err.max(axis=0).tolist(), strict=True)),
        "root_residual": float(root.max()),
        "root_residual_components": dict(zip(_ROOT_KEYS, root.max(axis=0).tolist(), strict=True)),
        "prediction_root_residual_bw": float(np.abs(motion.tau[sl, :2]).max() / weight),
    }


def _ratio(a: float, b: float) -> float | None:
    return _f(a / b) if b > 0 else None


def contact_metrics(root: np.ndarray, agreement: np.ndarray, motion: Motion, sl: slice) -> dict:
    """Soft-contact metrics of the module docstring; root (N, 3), agreement (N, 6) bool."""
    bw = motion.skeleton.total_mass * motion.skeleton.gravity
    r = root[sl] / bw
    return {"root_residual_rms_bw": dict(zip(_ROOT_KEYS, np.sqrt(np.mean(r**2, axis=0)).tolist(), strict=True)),
            "root_residual_max_bw": dict(zip(_ROOT_KEYS, np.abs(r).max(axis=0).tolist(), strict=True)),
            "contact_agreement": float(np.mean(agreement[sl]))}


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else float("nan")


def forward_metrics(fw: ForwardReplay, open_loop: ForwardReplay | None, motion: Motion,
                    t0: float, t1: float) -> dict:
    """Metrics of the module docstring for the steps with t0 <= time <= t1 (s)."""
    bw = motion.skeleton.total_mass * motion.skeleton.gravity
    w = (fw.time >= t0 - 1e-9) & (fw.time <= t1 + 1e-9)
    if fw.fall_time is not None:  # a fallen body's forces say nothing about the prediction
        w &= fw.time < fw.fall_time
    upright = fw.end_time >= t1 - 1e-9 and (fw.fall_time is None or fw.fall_time > t1)
    out: dict = {"upright": bool(upright), "steps": int(w.sum())}
    if open_loop is not None:
        ol_end = open_loop.fall_time if open_loop.fall_time is not None else t1
        out["open_loop_upright_s"] = float(np.clip(min(ol_end, t1) - t0, 0.0, t1 - t0))
    if not w.any():  # the simulation ended (diverged) before this window
        return out
    e = fw.grf[w] - fw.grf_pred[w]
    out["grf_rmse_bw"] = {s: {a: _rms(e[:, f, i]) / bw for i, a in enumerate(AXES)} for f, s in enumerate(SIDES)}
    track = np.degrees(fw.q[w][:, list(ACTUATED_DOFS)] - fw.q_ref[w][:, list(ACTUATED_DOFS)])
    out["tracking_rmse_deg"] = _rms(track)
    out["tracking_rmse_deg_per_joint"] = dict(zip(_ACT_NAMES, [_rms(track[:, j]) for j in range(track.shape[1])],
                                                  strict=True))
    total = _rms(fw.tau[w])
    out["feedback_share"] = _f(_rms(fw.feedback[w]) / total) if total > 0 else 0.0
    fb, tau_w = fw.feedback[w], fw.tau[w]
    out["feedback_share_per_joint"] = {
        n: {"rms": _ratio(_rms(fb[:, j]), _rms(tau_w[:, j])),
            "peak": _ratio(np.abs(fb[:, j]).max(), np.abs(tau_w[:, j]).max())}
        for j, n in enumerate(_ACT_NAMES)}
    cop, span = fw.cop[w], fw.span[w]
    lo, hi = np.minimum(span[..., 0], span[..., 1]), np.maximum(span[..., 0], span[..., 1])
    loaded = np.isfinite(cop)
    inside = (cop > lo + COP_MARGIN_M) & (cop < hi - COP_MARGIN_M)
    out["cop_inside_share"] = float(inside[loaded].mean()) if loaded.any() else None
    pred = motion.cop()
    out["cop_rmse_m"] = {}
    for f, s in enumerate(SIDES):
        p = np.interp(fw.time[w], motion.time, pred[s])  # NaN where the prediction is unloaded
        both = np.isfinite(p) & loaded[:, f]
        out["cop_rmse_m"][s] = _rms(cop[both, f] - p[both]) if both.any() else None
    tau = fw.tau[w]
    ratio = np.where(tau >= 0, tau / fw.tau_upper, tau / fw.tau_lower)
    out["torque_limit_exceed_share"] = float(np.mean(np.any(ratio > 1.0, axis=1)))
    out["max_torque_limit_ratio"] = float(ratio.max())
    return out
