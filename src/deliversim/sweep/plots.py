"""Plots of a sweep (matplotlib, Agg): results against each swept parameter.

``sweep_<param>.png`` for every parameter with two or more values: peak |torque| of the
spine, elbow, knee and hip (N m; right side, the left is its mirror in a lift), the
NIOSH lifting index and the largest torque share of a limit (%), against the parameter.
One line per combination of the other swept parameters; cases that did not converge are
red crosses at the bottom of each panel (with their count in the title), never dropped.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from deliversim.viz.style import save_png

PANELS = (
    ("peak_spine_Nm", "Spine (L5/S1 proxy) peak", "N m"),
    ("peak_elbow_Nm", "Elbow peak (both arms)", "N m"),
    ("peak_knee_r_Nm", "Knee peak", "N m"),
    ("peak_hip_r_Nm", "Hip peak", "N m"),
    ("lifting_index", "NIOSH lifting index", "LI"),
    ("max_peak_share", "Largest torque share of a limit", "%"),
)
POPULATION_PANELS = (
    ("max_peak_share", "Largest torque share of a limit", "%"),
    ("spine_peak_Nm", "Spine (L5/S1 proxy) peak", "N m"),
    ("lifting_index", "NIOSH lifting index", "LI"),
)
SEX_STYLE = {"female": ("tab:red", "o"), "male": ("tab:blue", "s")}
UNITS = {"weight": "N", "duration": "s", "d1": "m", "h1": "m", "d2": "m", "h2": "m", "speed": "m/s"}
MAX_LEGEND = 10


def sweep_figure(rows: list[dict], grid: dict[str, tuple], param: str) -> Figure:
    """rows: result rows (None for missing); grid: swept parameter -> values; param: x axis."""
    others = [p for p in grid if p != param]
    if len({body_label(r) for r in rows}) > 1:  # one series per body too
        others.append("body")
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(body_label(r) if p == "body" else r[p] for p in others), []).append(r)
    bad = [r for r in rows if r["status"] != "converged"]
    fig = Figure(figsize=(12, 6.6), layout="constrained")
    axes = fig.subplots(2, 3, sharex=True)
    cmap = [f"C{i}" for i in range(10)]
    for ax, (col, title, unit) in zip(axes.flat, PANELS, strict=True):
        scale = 100.0 if unit == "%" else 1.0
        for k, (key, grp) in enumerate(groups.items()):
            ok = sorted((r for r in grp if r["status"] == "converged" and r[col] is not None), key=lambda r: r[param])
            if not ok:
                continue
            label = ", ".join(v if p == "body" else f"{p} = {v:g}" for p, v in zip(others, key, strict=True)) or None
            ax.plot([r[param] for r in ok], [scale * r[col] for r in ok], "o-", ms=4, lw=1.4,
                    color=cmap[k % 10], label=label if len(groups) <= MAX_LEGEND else None)
        if bad:
            ax.plot([r[param] for r in bad], np.full(len(bad), 0.03), "x", color="tab:red", ms=8, mew=2,
                    transform=ax.get_xaxis_transform(), clip_on=False, label="not converged")
        if col == "lifting_index":
            ax.axhline(1.0, color="tab:orange", ls="--", lw=1.0)
            ax.axhline(3.0, color="tab:red", ls="--", lw=1.0)
        if unit == "%":
            ax.axhline(100.0, color="k", ls="--", lw=1.0)
        ax.set_title(title + (f"  ({len(bad)} not converged)" if bad else ""), fontsize=10, y=1.0)
        ax.set_ylabel(unit)
        ax.grid(True, color="0.9", lw=0.6)
    for ax in axes[-1]:
        ax.set_xlabel(f"{param} ({UNITS.get(param, '')})")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, fontsize=8, loc="outside right upper")
    n_ok = sum(r["status"] == "converged" for r in rows)
    fig.suptitle(f"Sweep over {param}: {len(rows)} cases, {n_ok} converged"
                 + (f"; {len(groups)} series (legend left out)" if len(groups) > MAX_LEGEND else ""), fontsize=12)
    return fig


def write_sweep_figures(rows: list[dict], grid: dict[str, tuple], out_dir: str | Path, dpi: int = 110) -> dict:
    """sweep_<param>.png for every parameter with two or more values; returns {param: path}."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    for p, values in grid.items():
        if len(values) >= 2:
            paths[p] = out / f"sweep_{p}.png"
            save_png(sweep_figure(rows, grid, p), paths[p], dpi)
    return paths


def body_label(row: dict) -> str:
    """'female 1.53 m 51 kg' of a result row."""
    return f"{row['sex']} {row['stature']:.2f} m {row['body_mass']:.0f} kg"


def population_figure(rows: list[dict], grid: dict[str, tuple]) -> Figure:
    """Peak share of strength (%), spine peak moment (N m) and NIOSH lifting index against
    stature, one line per sex (and per combination of the swept task parameters), each
    point labelled with its body mass; cases that did not converge are red crosses."""
    fig = Figure(figsize=(13, 4.6), layout="constrained")
    axes = fig.subplots(1, 3, sharex=True)
    params = list(grid)
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["sex"], *(r[p] for p in params)), []).append(r)
    bad = [r for r in rows if r["status"] != "converged"]
    for ax, (col, title, unit) in zip(axes, POPULATION_PANELS, strict=True):
        scale = 100.0 if unit == "%" else 1.0
        for k, (key, grp) in enumerate(groups.items()):
            color, marker = SEX_STYLE[key[0]]
            ok = sorted((r for r in grp if r["status"] == "converged" and r[col] is not None),
                        key=lambda r: r["stature"])
            if not ok:
                continue
            extra = ", ".join(f"{p} = {v:g}" for p, v in zip(params, key[1:], strict=True))
            ls = ("-", "--", ":", "-.")[(k // 2) % 4]
            x, y = [r["stature"] for r in ok], [scale * r[col] for r in ok]
            ax.plot(x, y, marker=marker, ls=ls, color=color, ms=6, lw=1.4,
                    label=f"{key[0]}" + (f", {extra}" if extra else ""))
            for r, yi in zip(ok, y, strict=True):
                ax.annotate(f"{r['body_mass']:.0f} kg", (r["stature"], yi), textcoords="offset points", xytext=(4, 4),
                            fontsize=7, color=color)
        if bad:
            ax.plot([r["stature"] for r in bad], np.full(len(bad), 0.03), "x", color="tab:red", ms=8, mew=2,
                    transform=ax.get_xaxis_transform(), clip_on=False, label="not converged")
        if col == "lifting_index":
            ax.axhline(1.0, color="tab:orange", ls="--", lw=1.0)
            values = {round(r[col], 6) for r in rows if r["status"] == "converged" and r[col] is not None}
            if len(values) == 1:  # NIOSH sees the hands' places, not the worker
                title += ":\nthe task's, the same for every body"
        if unit == "%":
            ax.axhline(100.0, color="k", ls="--", lw=1.0)
        ax.set_title(title + (f"  ({len(bad)} not converged)" if bad else ""), fontsize=10, y=1.0)
        ax.set_ylabel(unit)
        ax.set_xlabel("stature (m)")
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")  # equal values: no '1e-7 + 1e2' axis
        top = max([scale * r[col] for r in rows if r["status"] == "converged" and r[col] is not None], default=1.0)
        ax.set_ylim(0.0, max(top * 1.15, 110.0 if unit == "%" else 1.2 if unit == "LI" else 1.0))
        ax.grid(True, color="0.9", lw=0.6)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:
        axes[0].legend(handles, labels, fontsize=8, loc="best")
    task = rows[0]["task"] if rows else ""
    fig.suptitle(f"{task} across the population: {len(rows)} cases "
                 f"({sum(r['status'] == 'converged' for r in rows)} converged); labels: body mass", fontsize=12)
    return fig


def write_population_figure(rows: list[dict], grid: dict[str, tuple], out_dir: str | Path, dpi: int = 110) -> Path:
    """figures/population.png of a sweep over bodies; returns its path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "population.png"
    save_png(population_figure(rows, grid), path, dpi)
    return path
