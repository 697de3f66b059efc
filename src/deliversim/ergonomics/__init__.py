"""Ergonomic assessment of a predicted motion: torque shares, spine moment, NIOSH.

Public API:
    ergonomic_summary(motion, task=None) -> dict    (ergonomics.json; see .summary)
    assess_lift(load_kg, origin, destination, task) -> NioshResult   (see .niosh)
    NioshTask(frequency, work_duration, coupling, asymmetry_deg, significant_control)
    rwl(h, v, d, a, fm, cm, units), multipliers(...), frequency_multiplier(...),
    coupling_multiplier(...)
    report_html(summary, ergo, fig_dir) -> str
    write_ergonomics(out_dir, motion, summary_dict, task=None) -> dict
"""

from __future__ import annotations

from pathlib import Path

from deliversim.ergonomics.niosh import (
    NioshResult,
    NioshTask,
    assess_lift,
    coupling_multiplier,
    frequency_multiplier,
    multipliers,
    rwl,
)
from deliversim.ergonomics.report_html import report_html
from deliversim.ergonomics.summary import ergonomic_summary

ERGONOMICS = "ergonomics.json"
REPORT = "report.html"
FIGURE = "figures/ergonomics.png"


def write_ergonomics(out_dir: str | Path, motion, summary_dict: dict, task: NioshTask | None = None,
                     ergo: dict | None = None) -> dict:
    """Write ergonomics.json, report.html and (unless ergo is given: the caller drew it with
    ``write_ergonomics_figure``) figures/ergonomics.png into out_dir, a run folder whose
    figures/ are already written; adds the headline numbers to summary_dict under
    'ergonomics'. ergo: the ``ergonomic_summary`` of (motion, task), if already computed.
    Returns the ergonomic summary."""
    from deliversim.motion.io import write_json

    out = Path(out_dir)
    if ergo is None:
        ergo = ergonomic_summary(motion, task)
        write_ergonomics_figure(out, motion, ergo)
    write_json(ergo, out / ERGONOMICS)
    summary_dict["ergonomics"] = {"file": ERGONOMICS, "report": REPORT, **ergo["headline"]}
    (out / REPORT).write_text(report_html(summary_dict, ergo, out / "figures"))
    return ergo


def write_ergonomics_figure(out_dir: str | Path, motion, ergo: dict) -> None:
    """figures/ergonomics.png of a run folder from its ergonomic summary."""
    from deliversim.ergonomics.figure import ergonomics_figure
    from deliversim.viz.figures import DPI
    from deliversim.viz.style import save_png

    path = Path(out_dir) / FIGURE
    path.parent.mkdir(parents=True, exist_ok=True)
    save_png(ergonomics_figure(motion, ergo), path, DPI)


__all__ = [
    "ERGONOMICS",
    "REPORT",
    "NioshResult",
    "NioshTask",
    "assess_lift",
    "coupling_multiplier",
    "ergonomic_summary",
    "frequency_multiplier",
    "multipliers",
    "report_html",
    "rwl",
    "write_ergonomics",
    "write_ergonomics_figure",
]
