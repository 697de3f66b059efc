"""The registry of task kinds a sweep can run, keyed by name.

A SweepTask says which settings class a case builds, which of its fields a grid may vary,
how to build the (cached) problems before a solve, and how to solve one case. A solve
returns the Motion (one or more phases) and the per-phase solver facts in the form of
``PhaseOutcome.summary()``; a solver failure raises ``SolveFailedError``. Adding the
five-phase delivery is one ``register_task(SweepTask('deliver', ...))`` with 'speed' among
its params; nothing else in the sweep changes.

Registered here: 'lift' and 'unload' (deliversim.tasks.lift; no walking speed), 'carry' and
'deliver' (walking speed among their parameters).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from deliversim.cli_errors import UsageError
from deliversim.tasks.settings import UNLOAD_DEFAULTS

SPEED_TASKS_NOTE = "walking speed applies to tasks that walk (carry, deliver)"


@dataclass(frozen=True)
class SweepTask:
    """One task kind.

    name: registry key (also the phase name of a lift/unload); params: settings fields a
    grid may vary, in table order; defaults(): the base settings; check(skel, settings):
    refuse inputs (UsageError) before anything is built; prepare(skel, settings): build the
    problems (cached per process); solve(skel, settings) -> (Motion, {phase: summary
    dict}); build_cache_misses(): a counter that grows when prepare builds.
    """

    name: str
    params: tuple[str, ...]
    defaults: Callable[[], Any]
    check: Callable[[Any, Any], None]
    prepare: Callable[[Any, Any], None]
    solve: Callable[[Any, Any], tuple[Any, dict]]
    build_cache_misses: Callable[[], int]


TASKS: dict[str, SweepTask] = {}


def register_task(task: SweepTask) -> None:
    TASKS[task.name] = task


def get_task(name: str) -> SweepTask:
    if name not in TASKS:
        raise UsageError(f"task {name!r} cannot be swept; allowed: {', '.join(TASKS)}")
    return TASKS[name]


def check_params(task: SweepTask, names) -> None:
    """Refuse grid parameters the task does not have (speed for a lift, with the reason)."""
    for n in names:
        if n not in task.params:
            why = f" ({SPEED_TASKS_NOTE})" if n == "speed" else ""
            raise UsageError(f"task '{task.name}' has no parameter '{n}'{why}; "
                             f"sweepable for {task.name}: {', '.join(task.params)}")


def _lift_kind(name: str, geometry: dict) -> SweepTask:
    def defaults():
        from deliversim.tasks.settings import LiftSettings

        return LiftSettings(**geometry)

    def check(skel, settings):
        settings.validate(skel)  # ranges, and both box locations within reach

    def prepare(skel, settings):
        from deliversim.tasks.lift import lift_problem

        lift_problem(skel, settings.numerics, False)

    def solve(skel, settings):
        from deliversim.tasks.lift import solve_lift

        outcome = solve_lift(skel, settings, phase=name)
        return outcome.motion, {name: outcome.summary()}

    def misses():
        from deliversim.tasks.lift import lift_problem

        return lift_problem.cache_info().misses

    return SweepTask(name, ("weight", "duration", "d1", "h1", "d2", "h2"), defaults, check, prepare, solve, misses)


register_task(_lift_kind("lift", {}))  # the thesis baseline (LiftSettings defaults)
register_task(_lift_kind("unload", UNLOAD_DEFAULTS))


def _walk_kind(name: str) -> SweepTask:
    """'carry' (one step) and 'deliver' (all five phases): the tasks with a walking speed."""

    def defaults():
        if name == "carry":
            from deliversim.tasks.carry import CarrySettings

            return CarrySettings()
        from deliversim.tasks.deliver import DeliverySettings

        return DeliverySettings()

    def check(skel, settings):
        settings.validate() if name == "carry" else settings.validate(skel)  # a delivery: its box below the chin

    def prepare(skel, settings):
        if name == "deliver":
            from deliversim.tasks.deliver import prepare as prepare_delivery

            prepare_delivery(skel, settings)
            return
        from deliversim.tasks.carry import carry_problem
        from deliversim.tasks.carry_midstance import mid_stance_problem

        if settings.join == "mid_stance":
            mid_stance_problem(skel, settings.numerics, settings.rocker_end, settings.toe_roll,
                               np.radians(settings.pelvis_tilt))
        else:
            carry_problem(skel, settings.numerics, settings.landing == "heel", settings.rocker_end,
                          settings.toe_roll, np.radians(settings.pelvis_tilt))

    def solve(skel, settings):
        if name == "carry":
            from deliversim.tasks.carry_midstance import solve_step

            outcome = solve_step(skel, settings)
            return outcome.motion, {"carry": outcome.summary()}
        from deliversim.tasks.deliver import solve_delivery

        outcome = solve_delivery(skel, settings)
        return outcome.motion, outcome.summary()

    def misses():
        from deliversim.tasks.carry import carry_problem
        from deliversim.tasks.carry_midstance import _mid_stance_problem

        return carry_problem.cache_info().misses + _mid_stance_problem.cache_info().misses

    params = ("weight", "speed") if name == "carry" else ("weight", "speed", "d1", "h1", "d2", "h2")
    return SweepTask(name, params, defaults, check, prepare, solve, misses)


register_task(_walk_kind("carry"))
register_task(_walk_kind("deliver"))
