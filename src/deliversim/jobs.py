"""Run a task end to end: solve, then write the output contract into a run folder.

Everything is written into a temporary folder first and moved into place only when every
step succeeded: a bad input or a failed solve leaves nothing behind.
"""

from __future__ import annotations

import shutil
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from deliversim import __version__
from deliversim.model.skeleton import DOF_NAMES, Skeleton
from deliversim.motion.io import atomic_dir, write_json, write_trajectory_csv
from deliversim.motion.motion import Motion
from deliversim.output_paths import check_out_dir, check_out_file
from deliversim.tasks.clearance import box_position
from deliversim.tasks.dense import residual_report


def check_outputs(out: str | Path, rerun: str | None, video: str | None) -> None:
    """Refuse output paths that cannot be written (deliversim.output_paths), before any solve."""
    check_out_dir(out)
    if rerun is not None:
        check_out_file(rerun, "--rerun", ".rrd")
    if video is not None:
        check_out_file(video, "--video", ".mp4")


def summary(skel: Skeleton, command: str, inputs: dict, motion: Motion, phases: dict) -> dict:
    """The summary.json dict: inputs, body mass, and per phase the solver facts, peak torques
    and where the box sits (tasks.clearance.box_position)."""
    solve = sum(p["wall_time_s"] for p in phases.values())
    box = box_position(motion) if np.max(motion.box_mass) > 0 else {}
    for name, p in phases.items():  # peaks over the dense output (between the samples too)
        if name in motion.phases:
            peaks = np.abs(motion.tau[motion.phase == name]).max(axis=0)
            p["peak_torques"] = {n: float(v) for n, v in zip(DOF_NAMES, peaks, strict=True)}
            if name in box:
                p["box_position"] = box[name]
    return {
        "deliversim": __version__,
        "command": command,
        "inputs": inputs,
        "body_mass_kg": skel.total_mass,
        "body_weight_N": skel.total_mass * skel.gravity,
        "box_mass_kg": float(np.max(motion.box_mass)),
        "duration_s": motion.duration,
        "samples": len(motion.time),
        "solve_time_s": solve,
        "build_time_s": sum(p.get("build_time_s", 0.0) for p in phases.values()),
        "all_converged": all(p["success"] for p in phases.values()),
        "phases": phases,
        "peak_torques": motion.peak_torques(),
    } | residual_report(motion)


def write_run(
    out: str | Path,
    motion: Motion,
    summary_dict: dict,
    *,
    validate: bool = False,
    rerun: str | None = None,
    video: str | None = None,
    extra: Callable[[Path], None] | None = None,
    niosh=None,
    body=None,
) -> Path:
    """Write the run folder (trajectory.csv, summary.json, figures/, ergonomics.json and
    report.html, opensim/, optional validation, Rerun recording and video) atomically;
    returns the folder. niosh: a deliversim.ergonomics.NioshTask (None: an occasional lift);
    body: the deliversim.model.body.BodySpec of motion.skeleton (shipped in body/)."""
    from deliversim.ergonomics import ergonomic_summary, write_ergonomics, write_ergonomics_figure
    from deliversim.viz.background import FigureJobs
    from deliversim.viz.figures import figure_names, write_figure
    from deliversim.viz.gait_cycle import write_gait_cycle

    out = Path(out)
    moves: list[tuple[Path, Path]] = []
    with atomic_dir(out) as tmp:
        # The figures are drawn in child processes beside the rest (deliversim.viz.background).
        figures = FigureJobs()
        for name in figure_names("real"):  # one process each: they take about the same time
            figures.submit(write_figure, motion, tmp / "figures", name)
        step = summary_dict.get("phases", {}).get("carry", {}).get("duration_s")  # one carrying step
        figures.submit(write_gait_cycle, motion, step, tmp / "figures")
        ergo = ergonomic_summary(motion, niosh)
        figures.submit(write_ergonomics_figure, tmp, motion, ergo)
        figures.submit(write_trajectory_csv, motion, tmp / "trajectory.csv")  # 0.6 s, a file only
        from deliversim.model.body import write_body

        summary_dict["body"] = write_body(tmp, motion.skeleton, body)
        trace = None
        if validate or rerun is not None or video is not None:
            from deliversim.validate.report import (
                FIGURE,
                VALIDATION,
                failed_checks,
                grf_figure_png,
                run_validation,
                summary_lines,
            )

            report, fw, ol = run_validation(motion)
            trace = fw.as_trace()
            if validate:
                write_json(report, tmp / VALIDATION)
                figures.submit(_write_bytes_of, tmp / FIGURE, grf_figure_png, motion, fw, ol, report)
                summary_dict["validation"] = {"passed": report["passed"], "file": VALIDATION,
                                              "failed_checks": failed_checks(report)}
                sys.stdout.write("\n".join(summary_lines(report)) + "\n")
        if rerun is not None:
            from deliversim.viz import log_rerun

            tmp_rrd = tmp / ".recording.rrd"
            log_rerun(tmp_rrd, motion, trace)
            moves.append((tmp_rrd, Path(rerun)))
        if video is not None:
            from deliversim.viz import render_video

            tmp_mp4 = tmp / ".video.mp4"
            fwd = report["overall"]["forward"]
            if fwd["upright"]:
                # The MuJoCo forward simulation, the prediction as a translucent ghost.
                idx = np.clip(np.searchsorted(motion.time, fw.time + 1e-9, side="right") - 1, 0, len(motion.time) - 1)
                render_video(tmp_mp4, fw.q, fw.time, motion.box_mass[idx], skeleton=motion.skeleton, ghost=fw.q_ref,
                             phase=motion.phase[idx])
                shows = "the MuJoCo forward simulation, the prediction as a translucent ghost"
            else:
                # A fallen simulation's video shows its collapse and ends there: the prediction
                # itself, whole, and the fall where it can be seen (the Rerun recording).
                render_video(tmp_mp4, motion.q, motion.time, motion.box_mass, skeleton=motion.skeleton,
                             phase=motion.phase)
                shows = (f"the prediction played in the MuJoCo twin (the forward simulation fell at "
                         f"{fwd['fall_time_s']:.2f} s: validation.json, and the Rerun recording shows it)")
            summary_dict["video"] = shows
            sys.stdout.write(f"video: {shows}\n")
            moves.append((tmp_mp4, Path(video)))
        from deliversim.interop import write_opensim

        figures.submit(write_opensim, tmp / "opensim", motion)  # files only: beside the rest
        figures.wait()  # the report embeds the figures
        write_ergonomics(tmp, motion, summary_dict, niosh, ergo=ergo)
        if extra is not None:
            extra(tmp)
        write_json(summary_dict, tmp / "summary.json")
    for src_rel, dest in moves:
        src = out / src_rel.name
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(src, dest) if src.exists() else None  # also across file systems
    return out


def _write_bytes_of(path: Path, draw: Callable[..., bytes], *args) -> None:
    """path <- draw(*args) (a figure's PNG bytes), its folder made."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(draw(*args))


def finish_run(args, cfg, skel: Skeleton, command: str, motion: Motion, phases: dict, more: dict | None = None) -> Path:
    """summary.json (with the resolved configuration ``cfg`` and ``more``) and the run folder
    for the output options in ``args`` (out, validate, rerun, video)."""
    info = summary(skel, command, cfg.settings.as_dict(), motion, phases)
    info["config"] = cfg.as_dict()
    info.update(more or {})
    return write_run(
        args.out,
        motion,
        info,
        validate=args.validate,
        rerun=args.rerun,
        video=args.video,
        niosh=cfg.niosh,
        extra=cfg.write_resolved,
        body=cfg.body,
    )


def validation_exit(out: str | Path, validate: bool) -> int:
    """Exit status of a run written to out: 1 when --validate found a failed check (the
    last line printed names them), else 0."""
    if not validate:
        return 0
    import json

    from deliversim.validate.report import VALIDATION, failed_checks

    failed = failed_checks(json.loads((Path(out) / VALIDATION).read_text()))
    if not failed:
        return 0
    print(f"validation FAILED ({len(failed)} checks, see {Path(out) / VALIDATION}): {', '.join(failed)}")
    return 1
