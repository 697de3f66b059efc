"""Thesis-style PNG figures of a motion (matplotlib, Agg; no pyplot state).

``write_figures`` writes into a folder:

    motion.png          stick figure at a few instants (see deliversim.viz.stick)
    joint_angles.png    joint angles (deg) per DOF group; pelvis position (m)
    joint_torques.png   spine, shoulder, elbow, hip, knee, ankle, MTP (N m) and the root
                        residual (N, N m), which must stay ~0
    grf.png             ground reaction force per foot, vertical (z) and fore-aft (y) (N)

Phase boundaries are marked as vertical lines with the phase names on top. The time axis
is 'real' (s) or 'phase' (every phase an equal share, as thesis Figs 6.3-6.12). An
optional MuJoCo replay trace (format: deliversim.viz.trace) is overlaid dashed.

``compare_figures`` overlays one quantity of several motions over normalised time
(0-100 % of each motion), as thesis Figs 4.7-4.9.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from deliversim.model.skeleton import DOF_NAMES
from deliversim.motion.motion import Motion
from deliversim.viz.phases import PhaseSpan, axis_label, boundaries, check_time_axis, phase_spans, to_axis
from deliversim.viz.stick import draw_stick_figure
from deliversim.viz.style import BODY, SIDE_COLOR, save_png
from deliversim.viz.trace import check_trace

DPI = 130
OTHER_COLORS = {"global_rot": "tab:green", "spine": BODY, "shoulder": "tab:orange", "elbow": "tab:purple",
                "global_y": "tab:cyan", "global_z": "tab:brown"}
# Least y-axis span per unit, so that a flat curve looks flat (not magnified noise).
MIN_SPAN = {"angle (deg)": 5.0, "position (m)": 0.05, "torque (N m)": 2.0, "N, N m": 2.0, "force (N)": 10.0}
ROOT = ("global_y", "global_z", "global_rot")
ANGLE_GROUPS = (
    ("Pelvis rotation, trunk and arm", ("global_rot", "spine", "shoulder", "elbow")),
    ("Hip", ("hip_r", "hip_l")),
    ("Knee", ("knee_r", "knee_l")),
    ("Ankle", ("ankle_r", "ankle_l")),
    ("MTP (toes)", ("mtp_r", "mtp_l")),
    ("Pelvis position", ("global_y", "global_z")),
)
TORQUE_GROUPS = (
    ("Spine", ("spine",)), ("Shoulder", ("shoulder",)), ("Elbow", ("elbow",)), ("Hip", ("hip_r", "hip_l")),
    ("Knee", ("knee_r", "knee_l")), ("Ankle", ("ankle_r", "ankle_l")), ("MTP (toes)", ("mtp_r", "mtp_l")),
    ("Root residual (must be ~0)", ROOT),
)
SIDE_NAME = {"r": "right", "l": "left"}


def _color(dof: str):
    return SIDE_COLOR[dof[-1]] if _is_sided(dof) else OTHER_COLORS.get(dof, "k")


def _is_sided(dof: str) -> bool:
    return dof[-2:] in ("_r", "_l")


def _is_translation(dof: str) -> bool:
    return dof in ("global_y", "global_z")


def _line_width(dof: str) -> float:
    """Right limbs drawn wider, under the left, so both show when they coincide."""
    return 2.6 if dof.endswith("_r") else 1.5


def ensure_span(ax: Axes, span: float) -> None:
    """Widen the y limits of ax to at least ``span`` around their centre."""
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        c = (lo + hi) / 2
        ax.set_ylim(c - span / 2, c + span / 2)


def mark_phases(ax: Axes, spans: list[PhaseSpan], time_axis: str, labels: bool) -> None:
    """Vertical lines at the phase changes; phase names above the axes when labels."""
    for x in boundaries(spans, time_axis):
        ax.axvline(x, color="0.45", ls="--", lw=0.9, zorder=0)
    if labels:
        edges = [float(to_axis(spans[0].start, spans, time_axis)), *boundaries(spans, time_axis),
                 float(to_axis(spans[-1].end, spans, time_axis))]
        for sp, a, b in zip(spans, edges[:-1], edges[1:], strict=True):
            ax.text((a + b) / 2, 1.02, sp.name, transform=ax.get_xaxis_transform(), ha="center", va="bottom",
                    fontsize=8, color="0.25", clip_on=False)


def _grid(n_rows: int, n_cols: int, width: float = 11.0, row_h: float = 2.4) -> tuple[Figure, np.ndarray]:
    height = row_h * n_rows + 0.8
    fig = Figure(figsize=(width, height))
    axes = np.atleast_2d(fig.subplots(n_rows, n_cols, sharex=True, squeeze=False))
    fixed_margins(fig, left=0.75, right=0.15, top=0.95, bottom=0.5, hspace=0.62, wspace=0.85)
    return fig, axes


def fixed_margins(fig: Figure, left: float, right: float, top: float, bottom: float, hspace: float = 0.0,
                  wspace: float = 0.0) -> None:
    """Place the subplot grid with margins and gaps in inches: a fixed layout, computed once
    (matplotlib's constrained layout measures every label and costs as much as the drawing)."""
    w, h = fig.get_size_inches()
    gs = fig.axes[0].get_subplotspec().get_gridspec() if fig.axes else None
    n_rows, n_cols = gs.get_geometry() if gs is not None else (1, 1)
    cell_h = (h - top - bottom - hspace * (n_rows - 1)) / n_rows
    cell_w = (w - left - right - wspace * (n_cols - 1)) / n_cols
    fig.subplots_adjust(left=left / w, right=1 - right / w, top=1 - top / h, bottom=bottom / h,
                        hspace=hspace / cell_h if n_rows > 1 else 0.2, wspace=wspace / cell_w if n_cols > 1 else 0.2)


def _finish(fig: Figure, axes: np.ndarray, spans, time_axis: str, x_end: tuple[float, float], title: str,
            overlay: bool) -> None:
    for r, row in enumerate(axes):
        for ax in row:
            ax.grid(True, color="0.9", lw=0.6)
            ax.set_xlim(*x_end)
            mark_phases(ax, spans, time_axis, labels=r == 0)
    for ax in axes[-1]:
        ax.set_xlabel(axis_label(time_axis, len(spans)))
    if overlay:
        title += "    (solid: prediction, dashed: MuJoCo replay)"
    fig.suptitle(title, fontsize=12)


def _x(motion: Motion, spans, time_axis: str, t=None) -> np.ndarray:
    return to_axis(motion.time if t is None else t, spans, time_axis)


def _x_range(motion: Motion, spans, time_axis: str) -> tuple[float, float]:
    return (0.0, 100.0) if time_axis == "phase" else (float(motion.time[0]), float(motion.time[-1]))


def _series_figure(motion: Motion, groups, values: np.ndarray, trace_values, trace_t, unit_of, title: str,
                   time_axis: str, n_cols: int = 2) -> Figure:
    """One panel per group of DOFs; values (N, 14) of the motion, trace_values (M, 14) or None."""
    spans = phase_spans(motion.time, motion.phase)
    n_rows = -(-len(groups) // n_cols)
    fig, axes = _grid(n_rows, n_cols)
    x = _x(motion, spans, time_axis)
    for k, (name, dofs) in enumerate(groups):
        ax = axes.flat[k]
        for d in dofs:
            j = DOF_NAMES.index(d)
            ax.plot(x, values[:, j], color=_color(d), lw=_line_width(d), label=d)
            if trace_values is not None and dofs != ROOT:  # a replay has no root torque
                ax.plot(_x(motion, spans, time_axis, trace_t), trace_values[:, j], color=_color(d), lw=1.1,
                        ls=(0, (4, 2)), alpha=0.9)
        if dofs == ROOT:
            peak = float(np.max(np.abs(values[:, :3])))
            ax.text(0.02, 0.95, f"max |residual| = {peak:.2g}", transform=ax.transAxes, fontsize=8, va="top")
        ax.set_title(name, fontsize=10, pad=14, y=1.0)
        ax.set_ylabel(unit_of(dofs))
        ensure_span(ax, MIN_SPAN[unit_of(dofs)])
        if len(dofs) > 1 and not all(_is_sided(d) for d in dofs):  # sides: one legend for the figure
            ax.legend(fontsize=7, loc="best", ncol=2 if len(dofs) > 2 else 1, framealpha=0.8)
    for ax in axes.flat[len(groups):]:
        ax.set_visible(False)
    if any(_is_sided(d) for _, dofs in groups for d in dofs):
        sides = [Line2D([], [], color=SIDE_COLOR[s], lw=_line_width(f"x_{s}"), label=f"{SIDE_NAME[s]} (_{s})")
                 for s in ("r", "l")]
        fig.legend(handles=sides, fontsize=8, loc="upper right", ncol=2, frameon=False)
    _finish(fig, axes, spans, time_axis, _x_range(motion, spans, time_axis), title, trace_values is not None)
    return fig


def _to_display_angles(q: np.ndarray) -> np.ndarray:
    out = np.degrees(q)
    for d in ("global_y", "global_z"):
        out[:, DOF_NAMES.index(d)] = q[:, DOF_NAMES.index(d)]
    return out


def joint_angle_figure(motion: Motion, time_axis: str = "real", trace: dict | None = None) -> Figure:
    """Joint angles (deg) per DOF group and pelvis position (m); trace overlaid dashed."""
    tq = None if trace is None else _to_display_angles(trace["qpos"])
    return _series_figure(motion, ANGLE_GROUPS, _to_display_angles(motion.q), tq,
                          None if trace is None else trace["time"],
                          lambda dofs: "position (m)" if _is_translation(dofs[0]) else "angle (deg)",
                          "Joint angles", time_axis)


def joint_torque_figure(motion: Motion, time_axis: str = "real", trace: dict | None = None) -> Figure:
    """Joint torques (N m) per joint and the root residual (N, N m); trace overlaid dashed."""
    tt = None if trace is None else trace["tau"]
    return _series_figure(motion, TORQUE_GROUPS, motion.tau, tt, None if trace is None else trace["time"],
                          lambda dofs: "N, N m" if _is_translation(dofs[0]) else "torque (N m)",
                          "Joint torques", time_axis)


def grf_figure(motion: Motion, time_axis: str = "real", trace: dict | None = None) -> Figure:
    """Ground reaction force per foot: vertical z (top row) and fore-aft y (bottom row) (N)."""
    spans = phase_spans(motion.time, motion.phase)
    fig, axes = _grid(2, 2, row_h=2.8)
    grf = motion.grf()
    x = _x(motion, spans, time_axis)
    weight = (motion.skeleton.total_mass + motion.box_mass) * motion.skeleton.gravity
    for c, s in enumerate(("r", "l")):
        for r, (axis, comp) in enumerate((("z", 1), ("y", 0))):
            ax = axes[r, c]
            if axis == "z":
                ax.plot(x, weight, color="0.55", lw=1.0, ls=":", label="body + box weight")
            ax.plot(x, grf[s][:, comp], color=SIDE_COLOR[s], lw=1.8, label=f"{SIDE_NAME[s]} foot {axis}")
            if trace is not None:
                ax.plot(_x(motion, spans, time_axis, trace["time"]), trace["grf"][s][:, comp], color=SIDE_COLOR[s],
                        lw=1.1, ls=(0, (4, 2)), label="MuJoCo")
            ax.set_title(f"{SIDE_NAME[s].capitalize()} foot, {'vertical' if axis == 'z' else 'fore-aft'} ({axis})",
                         fontsize=10, pad=14, y=1.0)
            ax.set_ylabel("force (N)")
            ensure_span(ax, MIN_SPAN["force (N)"])
            ax.legend(fontsize=7, loc="best")
    _finish(fig, axes, spans, time_axis, _x_range(motion, spans, time_axis), "Ground reaction forces",
            trace is not None)
    return fig


def stick_figure(motion: Motion, n: int = 9) -> Figure:
    """The stick-figure picture (see deliversim.viz.stick), sized to its content."""
    fig = Figure(figsize=(10, 5))
    ax = fig.subplots()
    draw_stick_figure(ax, motion, n)
    lo, hi = ax.get_xlim()
    z0, z1 = ax.get_ylim()
    fig.set_size_inches(min(16.0, max(5.0, 3.2 * (hi - lo) / (z1 - z0) + 1.0)), 4.6)
    fixed_margins(fig, left=0.6, right=0.2, top=0.4, bottom=0.85)
    legend = [Line2D([], [], color=SIDE_COLOR["r"], lw=2, label="right leg"),
              Line2D([], [], color=SIDE_COLOR["l"], lw=2, label="left leg (behind)"),
              Line2D([], [], color=BODY, lw=2, label="trunk, head, arm")]
    fig.legend(handles=legend, fontsize=8, loc="lower center", ncol=3, frameon=False)
    ax.set_title(f"Motion: {', '.join(motion.phases)} ({motion.duration:.2f} s; earlier instants fainter)",
                 fontsize=11, y=1.0)
    return fig


# name -> (motion, time_axis, trace) -> Figure; the stick figure has no time axis (nor trace)
FIGURES = {
    "motion": lambda motion, time_axis, trace: stick_figure(motion),
    "joint_angles": joint_angle_figure,
    "joint_torques": joint_torque_figure,
    "grf": grf_figure,
}


def figure_names(time_axis: str = "real") -> list[str]:
    """The figures write_figures draws on time_axis: the stick figure ('motion') only on the
    real one (it has no time axis, so the phase-axis set would draw it twice)."""
    check_time_axis(time_axis)
    return [n for n in FIGURES if time_axis == "real" or n != "motion"]


def write_figure(motion: Motion, out_dir: str | Path, name: str, compare: dict | None = None, *,
                 time_axis: str = "real", dpi: int = DPI) -> Path:
    """Write one of figure_names(time_axis) as out_dir/<name>.png; returns its path (the
    arguments as for write_figures). One figure at a time, so that a run folder's figures
    can be drawn in separate processes (deliversim.viz.background)."""
    if name not in figure_names(time_axis):
        raise ValueError(f"no figure {name!r} on the {time_axis} axis; one of {figure_names(time_axis)}")
    trace = None if compare is None else check_trace(compare)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fig = FIGURES[name](motion, time_axis, trace)
    path = out / f"{name}.png"
    save_png(fig, path, dpi)
    return path


def write_figures(motion: Motion, out_dir: str | Path, compare: dict | None = None, *,
                  time_axis: str = "real", dpi: int = DPI) -> dict[str, Path]:
    """Write motion.png (only for time_axis 'real'), joint_angles.png, joint_torques.png,
    grf.png.

    compare: a MuJoCo replay trace (format in deliversim.viz.trace), overlaid dashed on
    the angle, torque and GRF figures; None for the prediction alone.
    time_axis: 'real' (s) or 'phase' (each phase an equal share of the axis, %).
    Returns {'motion' (real axis only) | 'joint_angles' | 'joint_torques' | 'grf': path}.
    """
    return {n: write_figure(motion, out_dir, n, compare, time_axis=time_axis, dpi=dpi)
            for n in figure_names(time_axis)}


COMPARE_TITLES = {"grf_r_z": "Right foot vertical GRF", "grf_r_y": "Right foot fore-aft GRF",
                  "grf_l_z": "Left foot vertical GRF", "grf_l_y": "Left foot fore-aft GRF"}


def _pretty(dof: str) -> str:
    """'knee_r' -> 'right knee', 'global_rot' -> 'global rot'."""
    if dof[-2:] in ("_r", "_l"):
        return f"{SIDE_NAME[dof[-1]]} {dof[:-2]}"
    return dof.replace("_", " ")


def _quantity(motion: Motion, q: str) -> tuple[np.ndarray, str, str]:
    """(values (N,), title, unit) of a named quantity: a DOF's torque or grf_<side>_<axis>."""
    if q in DOF_NAMES:
        unit = "N" if _is_translation(q) else "N m"
        return motion.tau[:, DOF_NAMES.index(q)], f"{_pretty(q)} joint torque", unit
    if q in COMPARE_TITLES:
        _, s, a = q.split("_")
        return motion.grf()[s][:, "yz".index(a)], COMPARE_TITLES[q], "N"
    raise ValueError(f"unknown quantity {q!r}: use a DOF name {DOF_NAMES} or one of {tuple(COMPARE_TITLES)}")


def compare_figure(motions: dict[str, Motion], quantity: str) -> Figure:
    """One quantity of the labelled motions over normalised time (0-100 % of each), overlaid."""
    styles = ["-", (0, (5, 2)), (0, (1, 1.5)), "-.", (0, (8, 2, 1, 2))]
    colors = ["k", "tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange"]
    fig = Figure(figsize=(6.4, 3.8), layout="constrained")
    ax = fig.subplots()
    title = unit = ""
    for k, (label, m) in enumerate(motions.items()):
        v, title, unit = _quantity(m, quantity)
        x = (m.time - m.time[0]) / max(m.duration, 1e-12) * 100.0
        ax.plot(x, v, color=colors[k % len(colors)], ls=styles[k % len(styles)], lw=1.7, label=label)
    ax.axhline(0.0, color="0.6", lw=0.7, zorder=0)
    ax.set_xlim(0, 100)
    ax.set_xlabel("normalised time (% of the motion)")
    ax.set_ylabel(f"{'force' if unit == 'N' else 'torque'} ({unit})")
    ax.set_title(title[0].upper() + title[1:], fontsize=11, y=1.0)
    ax.grid(True, color="0.9", lw=0.6)
    ax.legend(fontsize=9)
    return fig


def compare_figures(motions: dict[str, Motion], out_dir: str | Path,
                    quantities: tuple[str, ...] = ("spine", "elbow", "knee_r"), *, dpi: int = DPI) -> dict[str, Path]:
    """One PNG per quantity, compare_<quantity>.png, overlaying the labelled motions.

    motions: label -> Motion (e.g. {'80 N': m80, '40 N': m40}); each is drawn over its own
    normalised time, 0-100 % of its duration (thesis Figs 4.7-4.9). quantities: DOF names
    (joint torque, N m) or grf_<r|l>_<y|z> (N). Returns {quantity: path}.
    """
    if not motions:
        raise ValueError("compare_figures needs at least one motion")
    for q in quantities:  # refuse before writing anything
        _quantity(next(iter(motions.values())), q)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    for q in quantities:
        paths[q] = out / f"compare_{q}.png"
        save_png(compare_figure(motions, q), paths[q], dpi)
    return paths
