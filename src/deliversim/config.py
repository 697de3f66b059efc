"""Config files (TOML) for the commands: read, check, merge with the command line, write back.

A run command reads ``--config FILE.toml`` with up to three tables, all optional: the
command's own ([lift], [unload], [carry], [deliver]: the fields of its settings class),
[numerics] (deliversim.tasks.settings.Numerics) and [niosh] (deliversim.ergonomics.NioshTask).
Precedence: an option typed on the command line wins over the file, the file over the
built-in default; output options stay on the command line. Unknown tables or keys, wrong
types and values out of range are a UsageError naming the file, table and key (exit 2).
The resolved configuration goes into summary.json ("config") and resolved_config.toml, so
``deliversim lift --config runs/lift/resolved_config.toml`` repeats the run exactly.

The format, with an example: docs/config.md.
"""

from __future__ import annotations

import argparse
import math
import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from deliversim import __version__
from deliversim.cli_errors import UsageError
from deliversim.toml_write import dumps_toml

RESOLVED = "resolved_config.toml"
# Settings fields that are not keys of the task's table: numerics has its own table,
# leg_length (the hip height the default step follows) comes from the body ([body]).
NOT_IN_TABLE = ("numerics", "leg_length")
# Ranges of the numerics (inclusive): (low, high); the solver cannot work outside them.
NUMERICS_RANGES = {
    "n_ctrl": (4, 60),  # cubic B-spline: at least 4 control points (rest at both ends)
    "n_samples": (3, 500),
    "max_iter": (1, 100000),
    "tol": (1e-14, 1.0),
    "constr_viol_tol": (1e-14, 1.0),
    "force_regularisation": (0.0, 1.0),
    "force_rate": (0.0, 1.0),
    "foot_force_rate": (0.0, 1.0),
    "torque_rate": (0.0, 1.0),
    "spine_torque_rate": (0.0, 1e4),
    "pelvis_acceleration": (0.0, 10.0),
    "joint_acceleration": (0.0, 10.0),
    "ankle_tendon": (0.0, 2000.0),
    "swing_clearance": (0.0, 0.1),  # m
    "landing_clearance": (0.0, 0.1),  # m
    "heel_pad": (1e-4, 0.03),  # m
    "heel_pad_load": (0.0, 10.0),
    "transition_force_scale": (0.0, 1000.0),
    "start_discomfort": (0.0, 100.0),
    "print_level": (0, 12),
    "mu_init": (1e-12, 1e3),
    "seeded_mumps_pivot_order": (0, 7),
    "seeded_bound_relax_factor": (0.0, 1e-2),
    "balance_checks": (0, 9),
    "balance_tolerance": (1e-6, 0.1),
}
NUMERICS_CHOICES = {"mu_strategy": ("adaptive", "monotone")}  # IPOPT's barrier update rules
NIOSH_RANGES = {"frequency": (0.0, 15.0), "asymmetry_deg": (0.0, 180.0)}
UNITS = {"d1": "m", "h1": "m", "d2": "m", "h2": "m", "weight": "N", "duration": "s", "speed": "m/s",
         "step_length": "m", "frequency": "lifts/min", "asymmetry_deg": "deg", "stature": "m", "body_mass": "kg"}


class ExplicitStore(argparse.Action):
    """argparse 'store' that also notes the option in ``namespace.explicit`` (a set of
    dests), so a config file can tell a typed value from a default."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, values)
        explicit = set(getattr(namespace, "explicit", set()))
        explicit.add(self.dest)
        namespace.explicit = explicit


def explicit_options(args: argparse.Namespace) -> set[str]:
    """The dests given on the command line (through ExplicitStore)."""
    return set(getattr(args, "explicit", set()))


# --- reading and checking ------------------------------------------------------------------

def load_toml(path: str | Path) -> dict:
    """The parsed file; a UsageError (one line) when it is missing or not TOML."""
    p = Path(path)
    if not p.is_file():
        raise UsageError(f"--config {p}: no such file")
    try:
        with open(p, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as e:
        raise UsageError(f"{p}: not valid TOML: {e}") from None
    except UnicodeDecodeError:
        raise UsageError(f"{p}: not valid TOML: not UTF-8 text") from None


def check_tables(data: dict, allowed: tuple[str, ...], path: str | Path) -> None:
    """Every top-level entry must be one of the allowed tables."""
    for k, v in data.items():
        if k not in allowed:
            raise UsageError(f"{path}: unknown table [{k}]; allowed: {', '.join(f'[{a}]' for a in allowed)}")
        if not isinstance(v, dict):
            raise UsageError(f"{path}: '{k}' must be a table [{k}], not a value")


def kind_of(default: Any) -> type:
    """The type a key takes, from its default value (None defaults take a float)."""
    return float if default is None else type(default)


def coerce(value: Any, kind: type, where: str) -> Any:
    """value as kind (int accepted for float); UsageError naming ``where`` otherwise."""
    unit = UNITS.get(where.rsplit(" ", 1)[-1], "")
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise UsageError(f"{where} = {value!r} must be a number{f' ({unit})' if unit else ''}")
        if not math.isfinite(value):
            raise UsageError(f"{where} = {value!r} must be a finite number")
        return float(value)
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise UsageError(f"{where} = {value!r} must be an integer")
        return value
    if kind is bool:
        if not isinstance(value, bool):
            raise UsageError(f"{where} = {value!r} must be true or false")
        return value
    if kind is str:
        if not isinstance(value, str):
            raise UsageError(f"{where} = {value!r} must be a string")
        return value
    raise TypeError(f"no config type for {kind}")


def read_table(table: dict, defaults: dict, where: str) -> dict:
    """Keys of one table, checked against the known keys (those of defaults) and coerced."""
    out = {}
    for k, v in table.items():
        if k not in defaults:
            raise UsageError(f"{where} unknown key '{k}'; allowed: {', '.join(defaults)}")
        out[k] = coerce(v, kind_of(defaults[k]), f"{where} {k}")
    return out


def check_ranges(values: dict, ranges: dict, where: str, choices: dict | None = None) -> None:
    """Numbers within their (inclusive) ranges, strings among their choices (keys absent from
    values are skipped)."""
    for k, allowed in (choices or {}).items():
        if k in values and values[k] not in allowed:
            raise UsageError(f"{where} {k} = {values[k]!r} is not allowed; allowed: {', '.join(allowed)}")
    for k, (lo, hi) in ranges.items():
        if k not in values:
            continue
        v = values[k]
        if not lo <= v <= hi:
            raise UsageError(f"{where} {k} = {v:g} is out of range; allowed: [{lo:g}, {hi:g}]")


def numerics_defaults(numerics) -> dict:
    return {f.name: getattr(numerics, f.name) for f in fields(numerics)}


def resolve_numerics(table: dict, default, where: str):
    """A Numerics from the [numerics] table over the default one; ranges checked."""
    vals = numerics_defaults(default) | read_table(table, numerics_defaults(default), where)
    check_ranges(vals, NUMERICS_RANGES, where, NUMERICS_CHOICES)
    return replace(default, **vals)


def resolve_niosh(table: dict, where: str):
    """A NioshTask from the [niosh] table; ranges and choices checked."""
    from deliversim.ergonomics.niosh import CM_TABLE, WORK_DURATIONS, NioshTask

    default = NioshTask()
    vals = default.as_dict() | read_table(table, default.as_dict(), where)
    check_ranges(vals, NIOSH_RANGES, where, {"work_duration": tuple(WORK_DURATIONS), "coupling": tuple(CM_TABLE)})
    return NioshTask(**vals)


# --- task commands ---------------------------------------------------------------------------

@dataclass(frozen=True)
class TaskCommand:
    """A command that solves one task: its table name, settings class and the option dests
    that feed the settings (each a field of the settings class, named as the option's dest:
    --lift-duration -> lift_duration). A settings class with a ``numerics`` field gets a
    [numerics] table."""

    name: str
    settings_cls: type
    keys: tuple[str, ...]

    @property
    def tables(self) -> tuple[str, ...]:
        has_numerics = any(f.name == "numerics" for f in fields(self.settings_cls))
        return (self.name, *(("numerics",) if has_numerics else ()), "niosh", "body")


_TASK_COMMANDS: dict[str, TaskCommand] = {}


def register_task_command(name: str, settings_cls: type, keys: tuple[str, ...]) -> None:
    """Let command ``name`` take --config. Its table takes every field of settings_cls (but
    numerics, which has its own table); ``keys`` are the fields that are also options (marked
    with ExplicitStore, so that a typed option wins). The command then calls
    resolve_run_config(args) and passes ``niosh=cfg.niosh, extra=cfg.write_resolved`` to
    jobs.write_run."""
    _TASK_COMMANDS[name] = TaskCommand(name, settings_cls, tuple(keys))


def task_commands() -> dict[str, TaskCommand]:
    """The commands with a task table, by name (lift and unload share LiftSettings)."""
    if "lift" not in _TASK_COMMANDS:
        from deliversim.tasks.settings import LiftSettings

        for n in ("lift", "unload"):
            register_task_command(n, LiftSettings, ("d1", "h1", "d2", "h2", "weight", "duration"))
    return _TASK_COMMANDS


@dataclass(frozen=True)
class RunConfig:
    """The resolved inputs of one run: the task settings (numerics inside) and the NIOSH
    task facts; source is the config file read (None: command line and defaults only)."""

    command: str
    settings: Any
    niosh: Any
    source: str | None = None
    body: Any = None  # deliversim.model.body.BodySpec (None: the thesis's body)
    inputs: Any = None  # the settings as given, before the body's scale_task (None: settings)
    model: str | None = None  # the walking model named (tasks.walking_model; None: none named)

    def as_dict(self) -> dict:
        """{command: task fields, 'numerics': ..., 'niosh': ..., 'body': ...}: everything needed
        to repeat the run ([body] only for a body other than the thesis's). The task's box
        places are the unscaled inputs (the body's scale_task scales them again)."""
        s = self.settings if self.inputs is None else self.inputs
        task = {f.name: getattr(s, f.name) for f in fields(s) if f.name not in NOT_IN_TABLE}
        if self.model is not None:
            task = {"model": self.model, **task}
        numerics = {"numerics": numerics_defaults(s.numerics)} if hasattr(s, "numerics") else {}
        body = {}
        if self.body is not None and (self.body.personal or self.body.scale_task):
            body = {"body": self.body.as_dict()}
        return {self.command: task, **numerics, "niosh": self.niosh.as_dict(), **body}

    @property
    def skeleton(self):
        """The Skeleton of the run's body (deliversim.model.body.skeleton_for)."""
        from deliversim.model.body import skeleton_for

        return skeleton_for(self.body)

    def to_toml(self) -> str:
        head = (f"# deliversim {__version__}: the resolved configuration of `deliversim {self.command}`.\n"
                f"# Repeat the run with: deliversim {self.command} --config {RESOLVED}\n")
        return head + dumps_toml(self.as_dict())

    def write_resolved(self, out_dir: str | Path) -> Path:
        """Write resolved_config.toml into out_dir (use as write_run's ``extra``)."""
        p = Path(out_dir) / RESOLVED
        p.write_text(self.to_toml())
        return p


def _prefixed(e: UsageError, key_source: dict[str, str]) -> UsageError:
    """Name the file and table in a range error of the settings when the key came from it."""
    msg = str(e)
    key = msg.split(" ", 1)[0]
    src = key_source.get(key)
    return UsageError(f"{src} {msg}") if src else e


def resolve_run_config(args: argparse.Namespace) -> RunConfig:
    """Merge built-in defaults (the parser's), --config (args.config) and explicit options.

    args: the parsed namespace of a task command (args.command names it); options given on
    the command line are those in ``args.explicit`` (see ExplicitStore). Returns a RunConfig
    whose settings passed their range checks (settings.validate()).
    """
    cmd = task_commands()[args.command]
    path = getattr(args, "config", None)
    data = load_toml(path) if path else {}
    check_tables(data, cmd.tables, path)
    model = walking_model(args, data.get(cmd.name, {}), cmd, path)
    defaults = cmd.settings_cls() if model is None else cmd.settings_cls.for_model(model)
    base = {f.name: getattr(defaults, f.name) for f in fields(defaults) if f.name not in NOT_IN_TABLE}
    base |= {k: getattr(args, k) for k in cmd.keys if getattr(args, k, None) is not None}
    table = {k: v for k, v in data.get(cmd.name, {}).items() if k != "model" or model is None}
    file_vals = read_table(table, base, f"{path}: [{cmd.name}]")
    given = explicit_options(args)
    vals = dict(base)
    key_source = {}
    for k, v in file_vals.items():
        if k not in given:
            vals[k] = v
            key_source[k] = f"{path}: [{cmd.name}]"
    if hasattr(defaults, "numerics"):
        vals["numerics"] = resolve_numerics(data.get("numerics", {}), defaults.numerics, f"{path}: [numerics]")
    niosh = resolve_niosh(data.get("niosh", {}), f"{path}: [niosh]")
    from deliversim.model.body import scale_task, skeleton_for

    body = resolve_body(args, data.get("body", {}), path)
    if hasattr(cmd.settings_cls, "for_model"):
        # The walking model's fields only where given: its dependent defaults (a flat landing
        # takes the thesis's join) fill the rest (tasks.walking_model.model_fields).
        from deliversim.tasks.walking_model import DEFAULT_MODEL, HUMAN_FOOT

        named = set(file_vals) | given
        vals = {k: v for k, v in vals.items() if k not in HUMAN_FOOT or k in named}
        inputs = cmd.settings_cls.for_model(model or DEFAULT_MODEL, **vals)
    else:
        inputs = replace(defaults, **vals)
    settings = scale_task(inputs, body)
    if hasattr(settings, "leg_length"):  # the default step follows the body's legs
        settings = replace(settings, leg_length=skeleton_for(body).standing_height)
    try:
        settings.validate()
    except UsageError as e:
        raise _prefixed(e, key_source) from None
    return RunConfig(cmd.name, settings, niosh, None if path is None else str(path), body, inputs, model)


def walking_model(args: argparse.Namespace, table: dict, cmd: TaskCommand, path) -> str | None:
    """The walking model a walking command's run names (--model over its table's `model`
    key; tasks.walking_model), None when neither does or the task has none. Its values are
    the defaults the other keys and options then override."""
    if not hasattr(cmd.settings_cls, "for_model"):
        return None
    if getattr(args, "model", None) is not None:
        return args.model
    if "model" not in table:
        return None
    from deliversim.tasks.walking_model import MODELS

    where = f"{path}: [{cmd.name}] model"
    value = coerce(table["model"], str, where)
    if value not in MODELS:
        raise UsageError(f"{where} = {value!r} is not one of {', '.join(MODELS)}")
    return value


# --- writing ---------------------------------------------------------------------------------


# --- the body: --stature, --body-mass, --sex, --scale-task and [body] (docs/body.md) ---------

BODY_KEYS = {"stature": float, "body_mass": float, "sex": str, "scale_task": bool}


def add_body_options(p: argparse.ArgumentParser) -> None:
    """--stature, --body-mass, --sex and --scale-task on a run command."""
    from deliversim.model.anthropometry import SEXES

    g = p.add_argument_group("body (default: the thesis's 80 kg, 1.756 m man)")
    g.add_argument("--stature", type=float, metavar="M", action=ExplicitStore,
                   help="standing height (m); with --body-mass and --sex, scales the thesis's body (docs/body.md)")
    g.add_argument("--body-mass", type=float, metavar="KG", action=ExplicitStore, help="body mass (kg)")
    g.add_argument("--sex", choices=SEXES, action=ExplicitStore,
                   help="segment masses, inertias and strength by sex (de Leva 1996; default male)")
    g.add_argument("--scale-task", action="store_true",
                   help="scale the box places with stature / 1.756 m (default: the same workplace for every body)")


def resolve_body(args: argparse.Namespace, table: dict, path: str | None):
    """The deliversim.model.body.BodySpec of the options over the [body] table
    ([body] stature, body_mass, sex, scale_task) over the thesis's body; checked."""
    where = f"{path}: [body]"
    vals = {}
    for k, v in table.items():
        if k not in BODY_KEYS:
            raise UsageError(f"{where} unknown key '{k}'; allowed: {', '.join(BODY_KEYS)}")
        vals[k] = coerce(v, BODY_KEYS[k], f"{where} {k}")
    from_file = set(vals)
    given = explicit_options(args)
    for k in ("stature", "body_mass", "sex"):
        if k in given:
            vals[k] = getattr(args, k)
            from_file.discard(k)
    if getattr(args, "scale_task", False):
        vals["scale_task"] = True
        from_file.discard("scale_task")
    from deliversim.model.body import BodySpec

    body = BodySpec(**vals)
    try:
        return body.validate()
    except UsageError as e:
        raise UsageError(f"{where} {e}") if from_file else e from None
