"""`deliversim carry` and `deliversim deliver` (the walking commands)."""

from __future__ import annotations

import argparse
import sys


def _run(args, kind: str) -> int:
    from deliversim.config import resolve_run_config
    from deliversim.jobs import check_outputs, finish_run, validation_exit
    from deliversim.tasks.lift import SolveFailedError
    from deliversim.tasks.progress import reporting

    cfg = resolve_run_config(args)  # defaults < --config file < explicit options; ranges checked
    settings = cfg.settings
    check_outputs(args.out, args.rerun, args.video)
    skel = cfg.skeleton
    if kind == "deliver":
        settings.validate(skel)  # the box below this body's chin: a UsageError, exit 2
    try:
        with reporting(None if args.quiet else kind):
            if kind == "carry":
                from deliversim.tasks.carry_midstance import solve_step
                from deliversim.tasks.dense import dense_sequence

                outcome = solve_step(skel, settings)
                L = outcome.extra["step_length_m"]
                motion = dense_sequence([(outcome, k * L, k % 2 == 1, "carry") for k in range(args.steps)])
                phases = {"carry": outcome.summary()}
                boundaries, wall = None, outcome.result.wall_time
            else:
                from deliversim.tasks.deliver import solve_delivery

                outcome = solve_delivery(skel, settings)
                motion = outcome.dense_motion()
                phases = outcome.summary()
                boundaries = outcome.boundaries
                wall = outcome.solve_wall_time
    except SolveFailedError as e:
        sys.stderr.write(f"deliversim: {e}; nothing written\n")
        return 1
    more = {} if boundaries is None else {"phase_boundaries": boundaries, "solve_wall_time_s": round(wall, 4)}
    out = finish_run(args, cfg, skel, kind, motion, phases, more)
    solve = sum(p["wall_time_s"] for p in phases.values())
    build = sum(p.get("build_time_s", 0.0) for p in phases.values())
    timing = f"solve {solve:.1f} s" if boundaries is None else f"solve {wall:.1f} s (phases {solve:.1f} s, in parallel)"
    print(
        f"{kind}: all phases converged, {timing} for a {motion.duration:.2f} s motion "
        f"(build {build:.1f} s); wrote {out}"
    )
    return validation_exit(out, args.validate)


CARRY_KEYS = ("speed", "weight", "step_length", "discomfort", "landing", "rocker_end", "join", "toe_roll",
              "pelvis_tilt")
DELIVER_KEYS = (
    "weight",
    "d1",
    "h1",
    "d2",
    "h2",
    "lift_duration",
    "speed",
    "steps",
    "step_length",
    "discomfort",
    "d3",
    "h3",
    "unload_duration",
    "landing",
    "join",
    "rocker_end",
    "toe_roll",
    "pelvis_tilt",
    "start_steps",
)


def add_walk_parsers(sub, add_outputs) -> None:
    """Register `carry` and `deliver` on the subparsers `sub` (add_outputs adds --out etc.);
    both take --config FILE.toml ([carry] or [deliver] table; typed options win)."""
    from deliversim.config import ExplicitStore, add_body_options, register_task_command
    from deliversim.tasks.carry import JOINS, LANDINGS, CarrySettings
    from deliversim.tasks.deliver import DeliverySettings

    register_task_command("carry", CarrySettings, CARRY_KEYS)
    register_task_command("deliver", DeliverySettings, DELIVER_KEYS)
    store = {"action": ExplicitStore}
    c = sub.add_parser("carry", help="predict carrying steps (one step solved, the others mirrored)")
    _walk_options(c, store)
    c.add_argument("--config", metavar="FILE.toml",
                   help="inputs from a TOML file: [carry] (a model and the fields), [numerics], [body]; options win")
    add_body_options(c)
    _model_option(c, store)
    c.add_argument(
        "--landing",
        choices=LANDINGS,
        default=None,
        help="touch-down: flat, as in the thesis, or on the heel with the toes up, rolling down to flat "
        "(default: the model's)",
        **store,
    )
    c.add_argument("--join", choices=JOINS, default=None, help="where a step ends: at heel strike, as in the "
                   "thesis, or at mid-stance, repeating C2 (needs --landing heel; default: the model's)", **store)
    _foot_options(c, store)
    c.add_argument("--steps", type=int, default=2, help="steps written (default 2; the second is the mirror)")
    add_outputs(c, "runs/carry")
    c.set_defaults(func=lambda a: _run(a, "carry"))

    d = sub.add_parser("deliver", help="predict a whole delivery: lift, transition, carry, transition, unload")
    for k, v, what in (
        ("d1", 0.5, "lift start distance"),
        ("h1", 0.3, "lift start height"),
        ("d2", 0.2, "lift end distance"),
        ("h2", 1.0, "lift end height"),
        ("d3", 0.5, "unload end distance"),
        ("h3", 0.3, "unload end height"),
    ):
        d.add_argument(
            f"--{k}", type=float, default=v, metavar="M", help=f"box {what} from the ankles (m, default {v})", **store
        )
    d.add_argument(
        "--lift-duration", type=float, default=1.0, metavar="S", help="lift duration (s, default 1.0)", **store
    )
    d.add_argument(
        "--unload-duration", type=float, default=1.0, metavar="S", help="unload duration (s, default 1.0)", **store
    )
    brisk = (
        "; deliveries converged when tried from 0.8 to 1.4 m/s"
        " (at 1.4 for 80-120 N, with the elbow and hips at their torque limits)"
    )
    _walk_options(d, store, brisk)
    d.add_argument("--steps", type=int, default=2, help="carrying steps (default 2)", **store)
    _model_option(d, store)
    d.add_argument(
        "--landing",
        choices=LANDINGS,
        default=None,
        help="the carrying steps' touch-down: flat, as in the thesis, or on the heel, rolling down to flat "
        "(default: the model's)",
        **store,
    )
    d.add_argument(
        "--join",
        choices=JOINS,
        default=None,
        help="where the walking phases join: at heel strike or, with --landing heel, at mid-stance, where every "
        "join of the delivery is C2 (accelerations and contact forces continuous; default: the model's)",
        **store,
    )
    _foot_options(d, store, " (with --join mid_stance: in the transitions' push-offs too)")
    d.add_argument("--config", metavar="FILE.toml", help="inputs from a TOML file: [deliver], [numerics] (the walking "
                   "phases'), [body]; options win")
    add_body_options(d)
    add_outputs(d, "runs/deliver")
    d.set_defaults(func=lambda a: _run(a, "deliver"))


def _foot_options(p: argparse.ArgumentParser, store: dict, roll_note: str = "") -> None:
    """--rocker-end, --toe-roll, --pelvis-tilt (CarrySettings.rocker_end, toe_roll, pelvis_tilt)."""
    p.add_argument(
        "--rocker-end",
        type=float,
        default=None,
        metavar="S",
        help="with --landing heel: the fraction of the step by which the foot is flat (a multiple of 0.1; "
        "default: the model's, 0.2 thesis, 0.3 human)",
        **store,
    )
    p.add_argument("--toe-roll", type=float, default=None, metavar="S", help="the fraction of the step before "
                   "toe-off that the trailing foot rolls off its toes' tip (a multiple of 0.1 below 0.2; 0: it pivots "
                   f"on its ball until toe-off, as in the thesis; default: the model's, 0 thesis, 0.1 human)"
                   f"{roll_note}", **store)
    p.add_argument("--pelvis-tilt", type=float, default=None, metavar="DEG", help="the bound on the pelvis's pitch "
                   "while walking (deg, 1-30; default: the model's, 30 thesis (the data file's), 5 human)", **store)


def _model_option(p: argparse.ArgumentParser, store: dict) -> None:
    """--model (tasks.walking_model): the defaults of the walking options and [numerics]."""
    from deliversim.tasks.walking_model import MODELS

    p.add_argument("--model", choices=MODELS, default=None, help="the walking model: human (the default: heel "
                   "strike and toe roll, joined at mid-stance, passive joint moments and tendon) or thesis (the "
                   "thesis's formulation: flat feet joined at heel strike); the options below and [numerics] "
                   "override its values", **store)


def _walk_options(p: argparse.ArgumentParser, store: dict, speed_note: str = "") -> None:
    from deliversim.tasks.carry import C_DISCOMFORT_CARRY

    p.add_argument("--weight", type=float, default=80.0, metavar="N", help="box weight (N, default 80)", **store)
    p.add_argument(
        "--speed", type=float, default=1.2, metavar="M/S", help=f"walking speed (m/s, default 1.2{speed_note})", **store
    )
    p.add_argument(
        "--step-length",
        type=float,
        default=None,
        metavar="M",
        help="step length (m; default: dynamically similar for the model's legs, 0.54 m at 1.2 m/s)",
        **store,
    )
    p.add_argument(
        "--discomfort",
        type=float,
        default=C_DISCOMFORT_CARRY,
        metavar="C_J",
        help=f"weight of the legs' joint discomfort while carrying (default {C_DISCOMFORT_CARRY}; 0: effort only)",
        **store,
    )
