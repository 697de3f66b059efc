"""The ergonomics figure (PNG, matplotlib Agg): torque shares per joint and the spine moment.

Left: peak and RMS |torque| of every actuated joint as a share of its limit (%), with the
limit (100 %) marked. Right: the spine (L5/S1 proxy) moment over time with its integral
int |M| dt (shaded), phase boundaries marked.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from deliversim.ergonomics.summary import SPINE
from deliversim.motion.motion import Motion
from deliversim.viz.figures import fixed_margins, mark_phases
from deliversim.viz.phases import phase_spans


def ergonomics_figure(motion: Motion, summary: dict) -> Figure:
    """summary: the dict of deliversim.ergonomics.ergonomic_summary(motion)."""
    fig = Figure(figsize=(11, 4.2))
    ax_bar, ax_sp = fig.subplots(1, 2, width_ratios=(1.1, 1.0))
    fixed_margins(fig, left=1.0, right=0.2, top=0.55, bottom=0.6, wspace=0.9)
    joints = list(summary["joints"])
    y = np.arange(len(joints))
    peak = [100 * summary["joints"][j]["peak_share"] for j in joints]
    rms = [100 * summary["joints"][j]["rms_share"] for j in joints]
    ax_bar.barh(y + 0.2, peak, height=0.4, color="tab:red", label="peak")
    ax_bar.barh(y - 0.2, rms, height=0.4, color="tab:blue", label="RMS")
    ax_bar.axvline(100, color="k", lw=1.0, ls="--")
    ax_bar.set_yticks(y, joints, fontsize=8)
    ax_bar.invert_yaxis()
    ax_bar.set_xlim(0, max(110.0, 1.05 * max(peak)))
    ax_bar.set_xlabel("torque as a share of its limit (%)")
    ax_bar.set_title("Joint torque vs limit (shoulder, elbow: both arms)", fontsize=10, y=1.0)
    ax_bar.legend(fontsize=8, loc="lower right")
    ax_bar.grid(True, axis="x", color="0.9", lw=0.6)

    t, m = motion.time, motion.tau[:, SPINE]
    ax_sp.fill_between(t, 0, m, color="tab:purple", alpha=0.2, lw=0)
    ax_sp.plot(t, m, color="tab:purple", lw=1.8)
    ax_sp.axhline(0, color="0.6", lw=0.7)
    sp = summary["spine"]
    ax_sp.text(0.02, 0.96, f"peak |M| = {sp['peak_abs_Nm']:.0f} N m\nint |M| dt = {sp['integral_abs_Nms']:.0f} N m s",
               transform=ax_sp.transAxes, va="top", fontsize=8)
    ax_sp.set_xlim(float(t[0]), float(t[-1]))
    mark_phases(ax_sp, phase_spans(t, motion.phase), "real", labels=len(motion.phases) > 1)
    ax_sp.set_xlabel("time (s)")
    ax_sp.set_ylabel("spine moment (N m)")
    ax_sp.set_title("Spine moment (L5/S1 proxy)", fontsize=10, pad=14, y=1.0)
    ax_sp.grid(True, color="0.9", lw=0.6)
    return fig
