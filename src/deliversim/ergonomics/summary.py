"""The ergonomic summary of a Motion (one phase or a whole delivery).

Per actuated joint (spine .. mtp_l): peak and RMS torque, in N m and as a share of the
joint's torque limit (Skeleton.tau_lower / tau_upper, Tables 2.3-2.4 of the thesis). The
share of a sample is tau / tau_upper for tau >= 0 and tau / tau_lower for tau < 0, so it
is 1.0 at the limit in either direction; peak share = max over samples, RMS share =
sqrt(time mean of share^2). The one arm chain stands for both arms: the shoulder and
elbow limits (and torques) are for both arms together.

The spine joint torque (DOF 3, pelvis-trunk) is the proxy of the L5/S1 moment: its peak
|M| (N m) and its time integral int |M| dt (N m s, the cumulative low-back load) are given
for the whole motion and per phase.

Phases: consecutive samples with the same ``Motion.phase`` label form a segment. A segment
after the first starts at the previous segment's last sample (the phases of a stitched
delivery share that instant), so its time intervals, integrals and end points are its own
and the per-phase integrals add up to the whole; its peaks are over its own samples (the
shared one carries the previous phase's torques). For every lifting phase ('lift',
'unload' or a name starting with them) the NIOSH lifting equation is evaluated from the
motion itself: origin and destination are the hand (box) positions at the phase's first
and last instants, H measured from the midpoint between the ankles, V above the floor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deliversim.ergonomics.niosh import NioshTask, assess_lift
from deliversim.model.skeleton import ACTUATED_DOFS, DOF_NAMES
from deliversim.motion.motion import Motion

SPINE = DOF_NAMES.index("spine")
LIFTING_PHASES = ("lift", "unload")
AT_LIMIT_SHARE = 0.98  # a joint whose peak reaches this share of its limit is reported as at its limit
ARM_NOTE = ("The model's one arm chain stands for both arms: shoulder and elbow torques and their "
            "limits are for both arms together.")
SPINE_NOTE = ("Spine moment: the torque of the pelvis-trunk (spine) joint, the model's proxy of the "
              "L5/S1 moment; negative is an extensor moment (the back muscles hold the trunk up); its "
              "cumulative load is int |M| dt.")


@dataclass(frozen=True)
class Segment:
    """One phase of a motion: name, samples first..last inclusive (indices into the Motion);
    own: its first sample labelled with its name (first + 1 after the shared instant)."""

    name: str
    first: int
    last: int
    own: int | None = None


def segments(motion: Motion) -> list[Segment]:
    """Runs of equal phase labels; a repeated name gets a suffix ('transition#2')."""
    labels = np.asarray(motion.phase).astype(str)
    starts = [0, *(np.flatnonzero(labels[1:] != labels[:-1]) + 1)]
    ends = [*(s - 1 for s in starts[1:]), len(labels) - 1]
    out, seen = [], {}
    for k, (a, b) in enumerate(zip(starts, ends, strict=True)):
        name = str(labels[a])
        seen[name] = seen.get(name, 0) + 1
        out.append(Segment(name if seen[name] == 1 else f"{name}#{seen[name]}", a if k == 0 else a - 1, b, a))
    return out

PASSIVE_NOTE = ("Shares of strength are the muscles': in the phases solved with passive joint moments "
                "and tendons (the human walking model) the torque less what those tissues give, as the "
                "solver bounds it; the torques themselves (peaks, spine) are the net joint moments.")


def torque_share(motion: Motion) -> np.ndarray:
    """Per-sample |muscle torque| as a share of the strength in its direction, (N, 14) (1.0 =
    at the limit): the net torque less, in phases solved with passive structures (their
    info's "passive": Numerics.passive_moments, ankle_tendon), the passive joint moments and
    the tendon's, which the strength limits leave out (deliversim.dynamics.passive)."""
    skel = motion.skeleton
    tau = muscle_torques(motion)
    lim = np.where(tau >= 0, skel.tau_upper, -skel.tau_lower)
    return np.abs(tau) / lim


def muscle_torques(motion: Motion) -> np.ndarray:
    """(N, 14) the net torques less the passive structures' of each phase (see torque_share)."""
    from deliversim.dynamics.passive import feet_loads, passive_torques, tendon_torques

    tau = np.array(motion.tau, dtype=float)
    for name, info in motion.info.items():
        passive = info.get("passive") if isinstance(info, dict) else None
        rows = np.asarray(motion.phase) == name
        if not passive or not rows.any():
            continue
        q = motion.q[rows]
        if passive.get("passive_moments"):
            tau[rows] -= passive_torques(q)
        if passive.get("ankle_tendon"):
            weight = (motion.skeleton.total_mass + motion.box_mass[rows]) * motion.skeleton.gravity
            fz = feet_loads(motion.f_contact[rows] / weight[:, None])
            tau[rows] -= tendon_torques(q, fz, passive["ankle_tendon"])
    return tau


def _interval_weights(t: np.ndarray) -> np.ndarray:
    """Trapezoid weights w (N,) with sum w f = int f dt over t[0]..t[-1]."""
    if len(t) < 2:
        return np.zeros(len(t))
    dt = np.diff(t)
    w = np.zeros(len(t))
    w[:-1] += dt / 2
    w[1:] += dt / 2
    return w


def joint_stats(motion: Motion, first: int = 0, last: int | None = None, own: int | None = None) -> dict[str, dict]:
    """Peak and RMS torque per actuated joint over samples first..last (inclusive); the
    peaks over own..last only (own: the phase's own first sample; the shared instant before
    it carries the previous phase's torques, a join's jump is not this phase's peak).

    Returns {dof: {peak_Nm (signed value at the peak), peak_share, time_of_peak_s, rms_Nm,
    rms_share, limit_lower_Nm, limit_upper_Nm}}.
    """
    last = len(motion.time) - 1 if last is None else last
    sl = slice(first, last + 1)
    t, tau, share = motion.time[sl], motion.tau[sl], torque_share(motion)[sl]
    w = _interval_weights(t)
    T = float(t[-1] - t[0])
    skel = motion.skeleton
    k0 = 0 if own is None else min(own - first, len(t) - 1)
    out = {}
    for j in ACTUATED_DOFS:
        k = k0 + int(np.argmax(np.abs(tau[k0:, j])))

        def rms(x):
            return float(np.sqrt(np.sum(w * x**2) / T)) if T > 0 else float(np.abs(x[0]))

        out[DOF_NAMES[j]] = {
            "peak_Nm": float(tau[k, j]),
            "peak_share": float(np.max(share[k0:, j])),
            "time_of_peak_s": float(t[k]),
            "rms_Nm": rms(tau[:, j]),
            "rms_share": rms(share[:, j]),
            "limit_lower_Nm": float(skel.tau_lower[j]),
            "limit_upper_Nm": float(skel.tau_upper[j]),
        }
    return out


def spine_stats(motion: Motion, first: int = 0, last: int | None = None, own: int | None = None) -> dict[str, float]:
    """Spine (L5/S1 proxy) moment over samples first..last: peak |M| (N m) over own..last
    (as joint_stats), the signed value there, int |M| dt and int M dt (N m s)."""
    last = len(motion.time) - 1 if last is None else last
    sl = slice(first, last + 1)
    m, w = motion.tau[sl, SPINE], _interval_weights(motion.time[sl])
    k0 = 0 if own is None else min(own - first, len(m) - 1)
    k = k0 + int(np.argmax(np.abs(m[k0:])))
    return {
        "peak_abs_Nm": float(abs(m[k])),
        "peak_Nm": float(m[k]),
        "time_of_peak_s": float(motion.time[sl][k]),
        "integral_abs_Nms": float(np.sum(w * np.abs(m))),
        "integral_Nms": float(np.sum(w * m)),
    }


def is_lifting_phase(name: str) -> bool:
    return any(name == p or name.startswith(p) for p in LIFTING_PHASES)


def niosh_of_segment(motion: Motion, seg: Segment, task: NioshTask, points: dict | None = None) -> dict:
    """The NIOSH assessment of one lifting segment, with its spine moment beside it."""
    pts = motion.points() if points is None else points
    hand = pts["hand"]

    def at(i):
        mid = 0.5 * (pts["ankle_r"][i, 0] + pts["ankle_l"][i, 0])
        return float(hand[i, 0] - mid), float(hand[i, 1])

    load = float(np.max(motion.box_mass[seg.first:seg.last + 1]))
    res = assess_lift(load, at(seg.first), at(seg.last), task).as_dict()
    res["phase"] = seg.name
    res["spine"] = spine_stats(motion, seg.first, seg.last, seg.own)
    return res


def ergonomic_summary(motion: Motion, task: NioshTask | None = None) -> dict:
    """The dict written as ergonomics.json: whole motion, per phase, NIOSH per lifting phase.

    task: the NIOSH task facts (frequency, duration, coupling; default: an occasional lift).

    Keys: joints, spine (whole motion), phases {name: {duration_s, joints, spine}}, niosh
    (list, one per lifting phase), headline (the numbers summary.json repeats; at_limit:
    per phase the joints whose peak reaches AT_LIMIT_SHARE of their limit, with the share),
    notes.
    """
    task = NioshTask() if task is None else task
    segs = segments(motion)
    pts = motion.points()
    phases = {
        s.name: {
            "duration_s": float(motion.time[s.last] - motion.time[s.first]),
            "joints": joint_stats(motion, s.first, s.last, s.own),
            "spine": spine_stats(motion, s.first, s.last, s.own),
        }
        for s in segs
    }
    niosh = [niosh_of_segment(motion, s, task, pts) for s in segs if is_lifting_phase(s.name)]
    joints = joint_stats(motion)
    spine = spine_stats(motion)
    worst = max(joints, key=lambda j: joints[j]["peak_share"])
    at_limit = {name: {j: round(v["peak_share"], 3) for j, v in ph["joints"].items()
                       if v["peak_share"] >= AT_LIMIT_SHARE} for name, ph in phases.items()}
    lis = [n["lifting_index"] for n in niosh]
    headline = {
        "max_peak_share": joints[worst]["peak_share"],
        "max_peak_share_joint": worst,
        "spine_peak_Nm": spine["peak_abs_Nm"],
        "spine_integral_Nms": spine["integral_abs_Nms"],
        "lifting_index": None if not lis or any(li is None for li in lis) else max(lis),
        "rwl_kg": min((n["rwl_kg"] for n in niosh), default=None),
        "at_limit": {name: js for name, js in at_limit.items() if js},
    }
    return {
        "joints": joints,
        "spine": spine,
        "phases": phases,
        "niosh": niosh,
        "niosh_task": task.as_dict(),
        "headline": headline,
        "notes": [ARM_NOTE, SPINE_NOTE] + [PASSIVE_NOTE] * any(
            isinstance(i, dict) and i.get("passive") for i in motion.info.values()),
    }
