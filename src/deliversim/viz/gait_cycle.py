"""The carrying gait against normal walking: one gait cycle of the predicted stride over a
published band (issue 15, item 7).

``stride(motion, step_duration)`` takes a step's time of carrying from the first foot to
land while carrying (the phase's start for steps joined at heel strike, half a step in for
those joined at mid-stance) and, because the steps are mirror images of each other
(tasks.carry: symmetry constraints), builds that leg's whole gait cycle from it: the
landing leg over that step (0-50 %), then the other leg over the same time (50-100 %).
``gait_cycle_figure`` draws hip and knee flexion, ankle dorsiflexion (deg) and that foot's
vertical GRF (body + box weights) over the band of ``normal_walking()`` (mean +- 1 SD;
source in its data file).
"""

from __future__ import annotations

from functools import lru_cache
from importlib.resources import files
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from deliversim.model.skeleton import DOF_NAMES
from deliversim.motion.motion import Motion
from deliversim.viz.figures import DPI, fixed_margins
from deliversim.viz.style import SIDE_COLOR, save_png

REFERENCE_FILE = "normal_walking.csv"
REFERENCE_LABEL = "normal walking, mean ± 1 SD (Schwartz et al. 2008, free speed)"
# (key, title, unit); keys index stride() and the reference table.
PANELS = (
    ("hip_flexion", "hip flexion", "deg"),
    ("knee_flexion", "knee flexion", "deg"),
    ("ankle_dorsiflexion", "ankle dorsiflexion", "deg"),
    ("vgrf", "vertical GRF of that foot", "body + box weights"),
)
CYCLE_POINTS = 201


@lru_cache(maxsize=1)
def normal_walking() -> dict[str, np.ndarray]:
    """The reference band: {'cycle_percent': (51,), '<key>_mean', '<key>_sd' for the PANELS
    keys}; angles in deg, the vertical GRF in body weights."""
    text = files("deliversim.viz").joinpath("data", REFERENCE_FILE).read_text()
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    header = lines[0].split(",")
    data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    out = {"cycle_percent": data[:, 0]}
    for col, name in enumerate(header[1:], start=1):
        key = name.replace("_deg", "").replace("_bw", "")
        out[key] = data[:, col]
    return out


def _foot_fz(motion: Motion, side: str) -> np.ndarray:
    """(N,) vertical force on one foot (N)."""
    return motion.f_contact[:, slice(1, 6, 2) if side == "r" else slice(7, 12, 2)].sum(axis=1)


def _heel_strike(motion: Motion, first: int, side: str) -> float:
    """Time (s) the landing foot touches down at the start of the carry phase. The output
    rows need not fall on it (the 200 Hz grid of a delivery); the contact forces are linear
    between the optimisation's samples and start from 0, so it is where the force's line
    through the first two rows of the phase crosses 0 (at most one row earlier)."""
    fz, t = _foot_fz(motion, side)[first : first + 2], motion.time[first : first + 2]
    if len(t) < 2 or fz[0] <= 0.0 or fz[1] <= fz[0]:
        return float(t[0])
    t_hs = t[0] - fz[0] * (t[1] - t[0]) / (fz[1] - fz[0])
    return float(max(t_hs, t[0] - (t[1] - t[0])))


def _first_touch_down(motion: Motion, carry: np.ndarray) -> tuple[int, str] | None:
    """(row, side): where the first foot to land while carrying lands, and that foot. A foot
    whose force's line through the phase's first two rows reaches zero within a row before
    them lands at the phase's start (steps joined at heel strike; the row is the phase's
    first: _heel_strike finds the instant); else the first row where a foot's force has
    risen from zero (half a step in, for steps joined at mid-stance). None if none lands."""
    fz = {side: _foot_fz(motion, side)[carry] for side in ("r", "l")}
    for side, f in fz.items():
        if f[1] > 0.0 and 0.0 <= f[0] <= f[1] - f[0]:
            return int(carry[0]), side
    found = []
    for side, f in fz.items():
        rise = np.flatnonzero((f[:-1] <= 0.0) & (f[1:] > 0.0))
        if rise.size:
            found.append((int(carry[rise[0] + 1]), side))
    return min(found) if found else None


def stride(motion: Motion, step_duration: float) -> dict[str, np.ndarray] | None:
    """One gait cycle of the leg that lands first while carrying (None without a carry phase
    or a full step of it after that landing): {'cycle_percent', 'hip_flexion',
    'knee_flexion', 'ankle_dorsiflexion' (deg), 'vgrf' (body + box weights)}, each
    (CYCLE_POINTS,), and 'side' ('r' or 'l')."""
    carry = np.flatnonzero(motion.phase == "carry")
    if carry.size < 2:
        return None
    landing = _first_touch_down(motion, carry)
    if landing is None:
        return None
    first, side = landing
    other = "l" if side == "r" else "r"
    t0 = _heel_strike(motion, first, side)
    end = t0 + step_duration
    row_dt = float(np.max(np.diff(motion.time[carry])))
    if motion.time[carry[-1]] < end - 1.5 * row_dt:  # the carrying stops before a step from the landing
        return None
    step_rows = carry[motion.time[carry] <= end]
    rows = np.arange(max(first - 2, 0), min(int(step_rows[-1]) + 2, len(motion.time)))
    t = motion.time[rows] - t0
    half = np.linspace(0.0, step_duration, (CYCLE_POINTS + 1) // 2)
    weight = (motion.skeleton.total_mass + float(np.max(motion.box_mass))) * motion.skeleton.gravity

    def leg(s: str, landing: bool) -> dict[str, np.ndarray]:
        q = motion.q[rows]
        col = {j: DOF_NAMES.index(f"{j}_{s}") for j in ("hip", "knee", "ankle")}
        angles = {
            "hip_flexion": -np.degrees(q[:, col["hip"]]),  # negative hip swings the thigh forward
            "knee_flexion": np.degrees(q[:, col["knee"]]),
            "ankle_dorsiflexion": -np.degrees(q[:, col["ankle"]]),  # positive ankle: toes down
        }
        out = {k: np.interp(half, t, v) for k, v in angles.items()}  # smooth: linear between rows
        # The forces kink where a foot lands (0 before, linear after), so they are interpolated
        # on one side of it only: the landing foot from its touch-down (0 N) on, the other foot
        # up to the step's end (it swings there and lands at the end).
        fz = _foot_fz(motion, s)[rows] / weight
        if landing:
            after = (t > 0.0) & np.isin(rows, carry)
            out["vgrf"] = np.interp(half, np.concatenate([[0.0], t[after]]), np.concatenate([[0.0], fz[after]]))
        else:
            before = t <= step_duration + 1e-9
            out["vgrf"] = np.interp(half, t[before], fz[before])
        return out

    first_half, second_half = leg(side, True), leg(other, False)
    out = {k: np.concatenate([first_half[k], second_half[k][1:]]) for k in first_half}
    out["cycle_percent"] = np.linspace(0.0, 100.0, len(out["vgrf"]))
    out["side"] = side
    return out


def gait_cycle_figure(motion: Motion, step_duration: float) -> Figure | None:
    """2 x 2 panels of the predicted gait cycle over the normal-walking band (None without a
    carry phase)."""
    pred = stride(motion, step_duration)
    if pred is None:
        return None
    ref = normal_walking()
    fig = Figure(figsize=(9.0, 6.2))
    axes = fig.subplots(2, 2, sharex=True)
    color = SIDE_COLOR[pred["side"]]
    for ax, (key, title, unit) in zip(axes.ravel(), PANELS, strict=True):
        m, sd = ref[f"{key}_mean"], ref[f"{key}_sd"]
        ax.fill_between(ref["cycle_percent"], m - sd, m + sd, color="0.8", lw=0, label=REFERENCE_LABEL)
        ax.plot(ref["cycle_percent"], m, color="0.5", lw=1.0)
        ax.plot(pred["cycle_percent"], pred[key], color=color, lw=1.8, label="prediction")
        ax.set_title(title, fontsize=10, y=1.0)
        ax.set_ylabel(unit)
        ax.grid(True, color="0.9", lw=0.6)
        ax.set_xlim(0.0, 100.0)
    for ax in axes[-1]:
        ax.set_xlabel("gait cycle (%; 0 = heel strike)")
    name = {"r": "right", "l": "left"}[pred["side"]]
    fig.suptitle(f"Carrying gait cycle ({name} leg) against normal walking", fontsize=12)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fixed_margins(fig, left=0.8, right=0.25, top=0.6, bottom=0.95, hspace=0.45, wspace=0.7)
    return fig


def write_gait_cycle(motion: Motion, step_duration: float | None, out_dir: str | Path, dpi: int = DPI) -> Path | None:
    """Write out_dir/gait_cycle.png when the motion has a carry phase and step_duration (s,
    one carrying step) is known; returns its path (None: nothing written)."""
    fig = None if step_duration is None else gait_cycle_figure(motion, step_duration)
    if fig is None:
        return None
    path = Path(out_dir) / "gait_cycle.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    save_png(fig, path, dpi)
    return path
