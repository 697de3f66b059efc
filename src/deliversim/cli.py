"""The ``deliversim`` command. Errors in the input give one line on stderr and exit 2."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from deliversim.cli_errors import UsageError
from deliversim.config import ExplicitStore


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump
        if "allowed" not in message and "choose from" not in message:  # say where the allowed ones are
            where = self.prog if " " in self.prog else f"{self.prog} COMMAND"
            message += f"; allowed: see '{where} --help'"
        sys.stderr.write(f"deliversim: error: {message}\n")
        sys.exit(2)


def _cmd_model(args) -> int:
    from deliversim.config import resolve_body
    from deliversim.model.body import skeleton_for
    from deliversim.model.mjcf import repo_mjcf_dir, write_mjcf

    body = resolve_body(args, {}, None)
    skel = skeleton_for(body)
    print(skel.summary())
    if args.write_mjcf is not None:
        if body.personal and not args.write_mjcf:
            raise UsageError("--write-mjcf without DIR writes the checkout's mjcf/ (the thesis's body); "
                             "give a folder for another body's twin")
        root = Path(args.write_mjcf) if args.write_mjcf else repo_mjcf_dir()
        print(f"\nwrote {write_mjcf(skel, root)}")
    return 0


def _cmd_validate(args) -> int:
    from deliversim.validate import ValidationInputError, summary_lines, validate_run_dir

    try:
        report = validate_run_dir(args.run_dir)
    except ValidationInputError as e:
        raise UsageError(str(e)) from None
    print("\n".join(summary_lines(report)))
    print(f"wrote {Path(args.run_dir) / 'validation.json'} and {Path(args.run_dir) / 'figures/validation_grf.png'}")
    return 0 if report["passed"] else 1


def _cmd_figures(args) -> int:
    from deliversim.validate import ValidationInputError
    from deliversim.validate.report import read_run_dir
    from deliversim.viz import write_figures

    try:
        motion = read_run_dir(args.run_dir)
    except ValidationInputError as e:
        raise UsageError(str(e)) from None
    out = Path(args.run_dir) / "figures" / ("phase_axis" if args.time_axis == "phase" else "")
    paths = write_figures(motion, out, time_axis=args.time_axis)
    print(f"wrote {', '.join(str(p) for p in paths.values())}")
    return 0


def _cmd_cache(args) -> int:
    from deliversim.cache import cache_dir, clear_cache

    d = cache_dir()
    if args.action == "clear":
        n = sum(1 for f in d.rglob("*") if f.is_file()) if d.exists() else 0
        clear_cache()
        print(f"cleared {d} ({n} files)")
        return 0
    files = sorted(f for f in d.rglob("*") if f.is_file()) if d.exists() else []
    size = sum(f.stat().st_size for f in files) / 1e6
    print(f"{d}: {len(files)} files, {size:.1f} MB (DELIVERSIM_CACHE moves it)")
    for f in files:
        print(f"  {f.relative_to(d)}  {f.stat().st_size / 1e3:.0f} kB")
    return 0


def _cmd_lift(args) -> int:
    from deliversim.config import resolve_run_config
    from deliversim.jobs import check_outputs, finish_run, validation_exit
    from deliversim.tasks.dense import evaluate_phase, uniform_times
    from deliversim.tasks.lift import SolveFailedError, solve_lift
    from deliversim.tasks.progress import reporting

    cfg = resolve_run_config(args)  # defaults < --config file < explicit options; ranges checked
    settings = cfg.settings
    check_outputs(args.out, args.rerun, args.video)
    skel = cfg.skeleton
    try:
        with reporting(None if args.quiet else args.command):
            outcome = solve_lift(skel, settings, phase=args.command)
    except SolveFailedError as e:
        sys.stderr.write(f"deliversim: {e}; nothing written\n")
        return 1
    motion = evaluate_phase(outcome, uniform_times(outcome.result.duration), args.command)
    out = finish_run(args, cfg, skel, args.command, motion, {args.command: outcome.summary()})
    r = outcome.result
    print(
        f"{args.command}: {r.status} in {r.iterations} iterations, {r.wall_time:.2f} s "
        f"(build {outcome.build_time:.1f} s), max constraint violation {r.max_violation:.1e}; wrote {out}"
    )
    return validation_exit(out, args.validate)


def _add_run_outputs(p: argparse.ArgumentParser, default_out: str) -> None:
    p.add_argument("--out", default=default_out, metavar="DIR", help=f"run folder (default {default_out})")
    p.add_argument("--validate", action="store_true", help="replay in MuJoCo; write validation.json")
    p.add_argument("--rerun", metavar="FILE.rrd", help="write a Rerun recording (prediction and MuJoCo)")
    p.add_argument("--video", metavar="FILE.mp4", help="render the MuJoCo replay off-screen (EGL) to mp4")
    p.add_argument("--quiet", action="store_true", help="no solver progress on stderr")


def build_parser() -> argparse.ArgumentParser:
    from deliversim.config import add_body_options
    from deliversim.tasks.settings import UNLOAD_DEFAULTS

    p = _Parser(prog="deliversim", description=__doc__)
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    m = sub.add_parser("model", help="print the model summary; --write-mjcf writes the MuJoCo twin")
    m.add_argument(
        "--write-mjcf",
        nargs="?",
        const="",
        default=None,
        metavar="DIR",
        help="folder to write deliversim_skeleton/ into (default: the checkout's mjcf/)",
    )
    add_body_options(m)
    m.set_defaults(func=_cmd_model)
    v = sub.add_parser(
        "validate",
        help="replay a run folder in MuJoCo; writes validation.json and a GRF figure (exit 1 when a check fails)",
    )
    v.add_argument("run_dir", metavar="RUN_DIR", help="output folder of a run (holds trajectory.csv)")
    v.set_defaults(func=_cmd_validate)
    f = sub.add_parser(
        "figures",
        help="draw a run folder's angle, torque and GRF figures again; --time-axis phase: each phase "
        "an equal share of the axis, into figures/phase_axis/",
    )
    f.add_argument("run_dir", metavar="RUN_DIR", help="output folder of a run (holds trajectory.csv)")
    f.add_argument("--time-axis", choices=("real", "phase"), default="phase",
                   help="phase (default): each phase 20 %% of a five-phase axis; real: seconds")
    f.set_defaults(func=_cmd_figures)
    k = sub.add_parser(
        "cache", help="show or clear the per-user cache of compiled derivatives and replay loop (rebuilt when needed)"
    )
    k.add_argument("action", choices=("show", "clear"), nargs="?", default="show")
    k.set_defaults(func=_cmd_cache)
    for name, defaults, text in (
        ("lift", {"d1": 0.5, "h1": 0.3, "d2": 0.2, "h2": 1.0}, "predict a lift (thesis baseline by default)"),
        ("unload", UNLOAD_DEFAULTS, "predict an unload: from holding the box to putting it down"),
    ):
        c = sub.add_parser(name, help=text)
        for k in ("d1", "h1", "d2", "h2"):
            where = "start" if k.endswith("1") else "end"
            what = "distance from the ankles" if k[0] == "d" else "height above the floor"
            c.add_argument(
                f"--{k}",
                type=float,
                default=defaults[k],
                action=ExplicitStore,
                metavar="M",
                help=f"box {where}: {what} (m, default {defaults[k]})",
            )
        c.add_argument(
            "--weight", type=float, default=80.0, action=ExplicitStore, metavar="N", help="box weight (N, default 80)"
        )
        c.add_argument(
            "--duration", type=float, default=1.0, action=ExplicitStore, metavar="S", help="duration (s, default 1.0)"
        )
        c.add_argument(
            "--config",
            metavar="FILE.toml",
            help=f"inputs from a TOML file: [{name}], [numerics], [niosh], [body]; options given here win",
        )
        add_body_options(c)
        _add_run_outputs(c, f"runs/{name}")
        c.set_defaults(func=_cmd_lift)
    from deliversim.cli_walk import add_walk_parsers
    from deliversim.sweep.cli import add_sweep_parser

    add_walk_parsers(sub, _add_run_outputs)

    add_sweep_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:  # the main job
        args = parser.parse_args(["model", "--write-mjcf"])
    try:
        return args.func(args)
    except UsageError as e:
        sys.stderr.write(f"deliversim: error: {e}\n")
        return 2


if __name__ == "__main__":
    sys.exit(main())
