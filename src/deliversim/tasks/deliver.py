"""The five-phase delivery (thesis chapter 6): lift, transition, carry (N steps),
transition, unload, each phase starting exactly where the previous one ended.

Frames: the lift stands with the ankles at y = 0. The first transition steps the left foot
forward (by a first step that is a design variable of that transition, within
FIRST_STEP_BOUNDS step lengths) and then the right foot one step length past it; the
carrying step (solved once, in its own frame with the right ball at y = 0) is shifted to
continue from there, and every second step is its mirror image (legs swapped). The
stopping transition is solved for a right-leading state (the carrying step's initial
state, shifted by the distance walked) and mirrored when the last step left the left foot
in front. The unload starts from the standing state with the feet together; its box
target is relative to the feet.

With landing = 'heel' the steps land on the heel, the start's first step too
('start_heel'), and the stop starts where the next step's roll-down ends ('stop_flat', at
HEEL_ROCKER_END of it): the motion plays that step up to there (a part with an `until`).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from deliversim.cli_errors import UsageError
from deliversim.model.mjcf import BOX_SIZE
from deliversim.model.skeleton import DOF_NAMES, Skeleton
from deliversim.motion.motion import Motion, concatenate
from deliversim.motion.shift import shift_motion
from deliversim.tasks import deliver_mid, progress, threads, workers
from deliversim.tasks.carry import (
    C_DISCOMFORT_CARRY,
    HUMAN_FOOT,
    THESIS_LEG_LENGTH,
    TOE_OFF,
    CarrySettings,
    carry_problem,
    human_numerics,
    model_fields,
    solve_carry,
    to_walking_motion,
    walking_guess,
)
from deliversim.tasks.carry_midstance import solve_step
from deliversim.tasks.coordinates import foot_space_of
from deliversim.tasks.deliver_mid import transition_of
from deliversim.tasks.dense import OUTPUT_RATE, dense_sequence
from deliversim.tasks.lift import PhaseOutcome, SolveFailedError, lift_problem, solve_lift
from deliversim.tasks.problem import CompiledPhase, SolveResult
from deliversim.tasks.refine import ROOT_RESIDUAL_STEPS, coarse_first, coarse_numerics, through_balance
from deliversim.tasks.seeds import nearest, seeds_enabled, solve_from_seed_or_guess, with_first_solve
from deliversim.tasks.settings import LiftSettings, Numerics
from deliversim.tasks.transition import (
    FIRST_STEP_GUESS,
    START_LEFT,
    START_RIGHT,
    box_ceiling,
    first_step,
    transition_numerics,
)
from deliversim.tasks.walking_model import seed_tag

# What a cold start's first solve relaxes (summary.json's "start" of the phase).
RELAXED = (f"the root residual relaxed to {' and '.join(f'{r:g}' for r in ROOT_RESIDUAL_STEPS)} weights "
           "and the box-below-chin rows released")

PHASES = ("lift", "transition_1", "carry", "transition_2", "unload")
# s, the stop's kinematic guess (from the flat foot a shorter one ended on a worse optimum:
# docs/findings/carrying.md, "The delivery on heel landings").
STOP_GUESS_DURATION = {"stop": 1.0, "stop_flat": 0.8}
MAX_STEPS = 20
START_STEPS = 3  # DeliverySettings.start_steps
START_STEP_CHOICES = (2, 3)


@dataclass(frozen=True)
class DeliverySettings:
    """Inputs of a delivery: the lift (box from (d1, h1) to (d2, h2) in lift_duration), the
    walk (speed, steps, step_length None = default, discomfort = c_j of the carrying step),
    the unload (box to (d3, h3) relative to the feet in unload_duration) and the box
    weight (N)."""

    weight: float = 80.0
    d1: float = 0.5
    h1: float = 0.3
    d2: float = 0.2
    h2: float = 1.0
    lift_duration: float = 1.0
    speed: float = 1.2
    steps: int = 2
    step_length: float | None = None
    discomfort: float = C_DISCOMFORT_CARRY
    d3: float = 0.5
    h3: float = 0.3
    unload_duration: float = 1.0
    # The walking fields default to the human model's (carry.HUMAN_FOOT, human_numerics;
    # tasks.walking_model); DeliverySettings.for_model("thesis") is the thesis's delivery.
    landing: str = HUMAN_FOOT["landing"]  # the step's touch-down (CarrySettings.landing); 'heel': see stop_kind
    join: str = HUMAN_FOOT["join"]  # where the walking phases join (CarrySettings.join); 'mid_stance': deliver_mid
    rocker_end: float = HUMAN_FOOT["rocker_end"]  # CarrySettings.rocker_end (a heel landing's roll-down)
    toe_roll: float = HUMAN_FOOT["toe_roll"]  # CarrySettings.toe_roll; with join 'mid_stance' the transitions' too
    pelvis_tilt: float = HUMAN_FOOT["pelvis_tilt"]  # deg, CarrySettings.pelvis_tilt (the carrying step's)
    # The steps of the gait initiation into a mid-stance step: 3 ('start_mid3', people reach
    # their steady speed within one to three) or 2 ('start_mid'); docs/findings/carrying.md,
    # "A start of three steps". A heel-strike join starts in the thesis's two.
    start_steps: int = START_STEPS
    # The walking phases' numerics (the carrying step's; the transitions take its model
    # options and objective terms on their own grid: transition.transition_numerics). The
    # lift and the unload keep the thesis's (LiftSettings).
    numerics: Numerics = field(default_factory=human_numerics)
    leg_length: float = THESIS_LEG_LENGTH  # m, the body's hip height (derived from the body, not an input)

    @classmethod
    def for_model(cls, model: str, **given) -> DeliverySettings:
        """The delivery of walking model `model` ('thesis', 'human': tasks.walking_model),
        the fields `given` over the model's (the thesis's start: two steps)."""
        return cls(**({"start_steps": 2} if model == "thesis" else {}) | model_fields(model, given))

    @property
    def start_kind(self) -> str:
        """The start transition: into a heel-landing step its first step lands on the heel too."""
        if self.join == "mid_stance":
            return "start_mid3" if self.start_steps == 3 else "start_mid"
        return "start_heel" if self.landing == "heel" else "start"

    @property
    def stop_kind(self) -> str:
        """The stop transition: from heel strike ('stop', after a flat landing) or, after a
        heel landing, from where its roll-down ends ('stop_flat', at s = HEEL_ROCKER_END of
        a step: the stop cannot follow the heel's arc from touch-down;
        docs/findings/carrying.md, "Landing on the heel"); from mid-stance ('stop_mid') with
        join = 'mid_stance'."""
        if self.join == "mid_stance":
            return "stop_mid"
        return "stop_flat" if self.landing == "heel" else "stop"

    @property
    def stop_from(self) -> float:
        """Where in a carrying step (fraction) the stop transition starts."""
        return self.rocker_end if self.landing == "heel" and self.join == "heel_strike" else 0.0

    def lift(self) -> LiftSettings:
        return LiftSettings(self.d1, self.h1, self.d2, self.h2, self.weight, self.lift_duration)

    def carry(self) -> CarrySettings:
        return CarrySettings(self.speed, self.weight, self.step_length, self.discomfort, leg_length=self.leg_length,
                             landing=self.landing, join=self.join, rocker_end=self.rocker_end,
                             toe_roll=self.toe_roll, pelvis_tilt=self.pelvis_tilt, numerics=self.numerics)

    def unload(self) -> LiftSettings:
        return LiftSettings(self.d2, self.h2, self.d3, self.h3, self.weight, self.unload_duration)

    def validate(self, skel: Skeleton | None = None) -> DeliverySettings:
        """Ranges; with skel also that the box can be carried below that body's chin."""
        if skel is not None:
            check_carry_height(skel, self.h2)
        if not isinstance(self.steps, int) or not 1 <= self.steps <= MAX_STEPS:
            raise UsageError(f"steps = {self.steps} is out of range; allowed: whole numbers 1..{MAX_STEPS}")
        if self.start_steps not in START_STEP_CHOICES:
            raise UsageError(f"start_steps = {self.start_steps!r} is not allowed; allowed: 2 or 3")
        self.lift().validate()
        self.carry().validate()
        self.unload().validate()
        return self

    def as_dict(self) -> dict:
        d = asdict(self)
        d["step_length"] = self.carry().length
        return d


def check_carry_height(skel: Skeleton, h2: float) -> None:
    """UsageError when a box lifted to h2 (m, its centre) rides above the body's chin
    standing upright: the walk carries it below the line of sight (carry.box_below_chin), so
    the start transition could not begin there (a short body with the thesis's 1.0 m)."""
    chin = skel.standing_height + skel.lengths["trunk"] + skel.chin[1]  # m above the floor, upright
    if h2 + BOX_SIZE / 2 > chin:
        raise UsageError(
            f"h2 = {h2:g} m puts the box's top {h2 + BOX_SIZE / 2:.2f} m above the floor, over this body's chin "
            f"({chin:.2f} m standing), where it cannot be carried; lower h2 to at most {chin - BOX_SIZE / 2:.2f} m "
            "or scale the task with the body (--scale-task)")


@dataclass
class DeliveryOutcome:
    motion: Motion
    phases: dict[str, PhaseOutcome] = field(default_factory=dict)
    boundaries: list[dict] = field(default_factory=list)
    solve_wall_time: float = 0.0  # s, all phases (independent ones at the same time), build apart
    # The motion's parts in order: (solved phase, y shift (m), mirrored, phase name).
    parts: list[tuple[PhaseOutcome, float, bool, str]] = field(default_factory=list)

    def summary(self) -> dict:
        return {name: o.summary() for name, o in self.phases.items()}

    def dense_motion(self, rate: float = OUTPUT_RATE) -> Motion:
        """The delivery on a uniform grid of `rate` Hz, every row evaluated from the solved
        phase it falls in (tasks/dense.py)."""
        return dense_sequence(self.parts, rate)


def _solve_transition(skel, settings, kind, params, guess, phase) -> tuple[PhaseOutcome, np.ndarray]:
    """Warm start from the stored seeds (a blend or the nearest), else from guess() (x0)."""
    pb = transition_of(skel, settings, kind)
    seed_kind = f"transition_{kind}{seed_tag(settings)}"
    r: SolveResult = solve_from_seed_or_guess(seed_kind, pb, params, guess)
    if not r.success:
        raise SolveFailedError(phase, r)
    motion = to_walking_motion(skel, r, float(params["box_mass"]), phase)
    return PhaseOutcome(motion, r, pb.build_time, seed_kind, pb, params), r.x


def step_problem(skel: Skeleton, settings: DeliverySettings) -> CompiledPhase:
    """The heel-strike step a delivery solves: its carrying step, or joined at mid-stance
    the flat step that the mid-stance step's cold guess starts from (carry_midstance)."""
    c = settings.carry()
    if settings.join == "mid_stance":
        return carry_problem(skel, c.numerics)
    return carry_problem(skel, c.numerics, c.landing == "heel", c.rocker_end, c.toe_roll, np.radians(c.pelvis_tilt))


def prepare(skel: Skeleton, settings: DeliverySettings) -> list[CompiledPhase]:
    """Build the five phases' solvers (and their twins for starts from the seeds, or with
    the seeds off for warm starts) here, so that the workers of solve_delivery only solve
    (deliversim.tasks.workers); returns them."""
    mid = settings.join == "mid_stance"
    problems = [
        lift_problem(skel, settings.lift().numerics, False, True),
        # (joined at mid-stance: the flat heel-strike step, the mid-stance step's cold guess)
        step_problem(skel, settings),
        transition_of(skel, settings, settings.start_kind),
        transition_of(skel, settings, settings.stop_kind),
        lift_problem(skel, settings.unload().numerics, True, False, mid),
    ]
    if mid:
        problems += deliver_mid.problems(skel, settings)
    for pb in problems:
        pb.seeded_solver if seeds_enabled() else pb.warm_solver  # noqa: B018 (built on first use)
    return problems


def solve_delivery(skel: Skeleton, settings: DeliverySettings) -> DeliveryOutcome:
    """Solve all five phases; raises SolveFailedError naming the phase that failed.

    Phases that do not need each other solve at the same time, in two processes
    (deliversim.tasks.workers): the lift with the carrying step, then the start transition
    with the stop transition and the unload after it."""
    settings.validate(skel)
    n_workers = threads.n_threads()  # a bad DELIVERSIM_THREADS is refused before any work
    problems = prepare(skel, settings)
    out = DeliveryOutcome(motion=None)  # type: ignore[arg-type]
    t0 = time.perf_counter()
    progress.phase("lift and carry", objective=False)
    lift, carry = workers.both(lambda: solve_lift(skel, settings.lift(), phase="lift", still_end=True),
                               lambda: solve_step(skel, settings.carry()), skel, problems, n_workers)
    out.phases["lift"] = lift
    progress.phase("transitions and unload", objective=False)
    (t1, shift1), (t2, unload, feet_y) = workers.both(
        lambda: _start_transition(skel, settings, lift, carry),
        lambda: _stop_and_unload(skel, settings, lift, carry), skel, problems, n_workers)
    out.solve_wall_time = time.perf_counter() - t0
    L = carry.extra["step_length_m"]
    shift2 = shift1 + settings.steps * L  # where the N steps leave the carrying frame
    t2.motion = shift_motion(t2.motion, shift2, False, "transition_2")
    unload.motion = shift_motion(unload.motion, shift2, False, "unload")
    out.phases["transition_1"] = t1
    # Carrying steps: the solved step, shifted; every second one mirrored.
    steps = [shift_motion(carry.motion, shift1 + k * L, k % 2 == 1, "carry") for k in range(settings.steps)]
    out.phases["carry"] = carry
    out.phases["transition_2"] = t2
    out.phases["unload"] = unload
    odd = settings.steps % 2 == 1
    out.parts = [(lift, 0.0, False, "lift"), (t1, shift1, False, "transition_1")]
    out.parts += [(carry, shift1 + k * L, k % 2 == 1, "carry") for k in range(settings.steps)]
    if settings.stop_from > 0.0:
        # The next step up to where the stop starts (its foot flat after the heel roll).
        upto = carry.motion.time <= settings.stop_from * carry.result.duration + 1e-9
        steps.append(shift_motion(_rows(carry.motion, upto), shift2, odd, "carry"))
        out.parts.append((carry, shift2, odd, "carry", settings.stop_from))
    parts = [lift.motion, t1.motion, *steps, t2.motion, unload.motion]
    out.parts += [(t2, shift2, odd, "transition_2"), (unload, shift2 + feet_y, False, "unload")]
    out.boundaries = boundary_mismatch(parts)
    out.motion = concatenate(parts)
    return out


def _carry_state_at(carry: PhaseOutcome, s: float) -> tuple[np.ndarray, np.ndarray]:
    """(u, du/dt) (14,) each of the carrying step at fraction s of it (0: right heel strike)."""
    return deliver_mid.state_at(carry, s)[:2]


def _rows(m: Motion, keep: np.ndarray) -> Motion:
    """The rows `keep` (bool mask) of motion m."""
    cols = {k: getattr(m, k)[keep] for k in ("time", "q", "qd", "qdd", "tau", "f_contact", "box_mass", "phase")}
    return Motion(m.skeleton, **cols, info=m.info)


def _carry_frame_shift(skel: Skeleton, carry: PhaseOutcome, first: float) -> float:
    """Where the first carrying step starts (m, the shift of the carrying step's frame):
    its right ball at 0 lands one step ahead of the left foot, which has made a first step
    of first * L from the standing feet."""
    return skel.lengths["foot"] + (1.0 + first) * carry.extra["step_length_m"]


def start_params(skel: Skeleton, settings, lift: PhaseOutcome, carry: PhaseOutcome) -> dict:
    """The start transition's parameters: from the lift's final state to the carrying
    step's first state (the latter in the frame of a first step of 0; the problem moves it)."""
    uc0, duc0 = _carry_state_at(carry, 0.0)
    return {
        "box_mass": settings.weight / skel.gravity,
        "ankle_y": [0.0, 0.0],
        "u0": foot_space_of(skel, lift.motion.q[-1])[0],
        "du0": np.zeros(14),
        "u1": _shifted_u(uc0, _carry_frame_shift(skel, carry, 0.0)),
        "du1": duc0,
        "step_length": carry.extra["step_length_m"],
        "box_ceiling": box_ceiling(lift.motion, -1),
        "F0": _last_forces(lift.motion),
    }


def start_guess(skel: Skeleton, p: CompiledPhase, params: dict) -> np.ndarray:
    """The start transition's kinematic guess on p (tasks.walking_guess): 1.6 s, the first
    step FIRST_STEP_GUESS, from the lift's rest into the carrying step's state."""
    u_guess = _shifted_u(np.asarray(params["u1"]), FIRST_STEP_GUESS * params["step_length"])
    feet = {"l": START_LEFT[:2], "r": (START_RIGHT[1], 1.0)}
    return walking_guess(skel, p, np.asarray(params["u0"]), u_guess, feet, (0.0, 0.0), 1.6, (FIRST_STEP_GUESS,),
                         velocities=(np.asarray(params["du0"]), np.asarray(params["du1"])))


def _start_transition(skel, settings, lift: PhaseOutcome, carry: PhaseOutcome) -> tuple[PhaseOutcome, float]:
    """Transition 1, from the lift's final state to the carrying step's first state, and
    the shift (m) of the carrying frame (_carry_frame_shift) that its first step gives."""
    if settings.start_kind in ("start_mid", "start_mid3"):
        return _start_into_mid_stance(skel, settings, lift, carry)
    L = carry.extra["step_length_m"]
    kind = settings.start_kind
    tpb = transition_of(skel, settings, kind)
    params = start_params(skel, settings, lift, carry)
    guess, first_solves = _coarse_balanced(skel, settings, kind, tpb, params, lambda p: start_guess(skel, p, params))
    if kind == "start_heel":
        guess = _flat_start_primal(skel, settings, lift, params)
    t1, x = _solve_transition(skel, settings, kind, params, guess, "transition_1")
    _note_first_solves(t1, first_solves, settings, kind)
    first = first_step(tpb, x)
    t1.extra = {"first_step": first, "first_step_m": first * L}
    return t1, _carry_frame_shift(skel, carry, first)


def _start_into_mid_stance(skel, settings, lift: PhaseOutcome, mid: PhaseOutcome) -> tuple[PhaseOutcome, float]:
    """Transition 1 into the mid-stance step ('start_mid3' or 'start_mid', C2 at both ends): from the seeds,
    else from the kinematic guess into the step (deliver_mid.start_mid_guess), solved on the
    coarse grid first (_coarse_balanced)."""
    heel = replace(settings, join="heel_strike")
    L = mid.extra["step_length_m"]
    kind = settings.start_kind
    more = 1.0 if kind == "start_mid3" else 0.0  # its steps after the first, beyond the two-step start's
    params = deliver_mid.start_mid_params(start_params(skel, heel, lift, mid), mid,
                                          _carry_frame_shift(skel, mid, more))
    pb = transition_of(skel, settings, kind)
    guess, first_solves = _coarse_balanced(skel, settings, kind, pb, params,
                                           lambda p: deliver_mid.start_mid_guess(skel, p, mid, params, kind))
    t1, x = _solve_transition(skel, settings, kind, params, guess, "transition_1")
    _note_first_solves(t1, first_solves, settings, kind)
    first = first_step(pb, x)
    t1.extra = {"first_step": first, "first_step_m": first * L}
    return t1, _carry_frame_shift(skel, mid, first + more)


def _coarse_balanced(skel, settings, kind: str, fine: CompiledPhase, params: dict, guess_on):
    """A cold guess() of transition `kind` (refine.coarse_first) and the list its first
    solves go to: guess_on(p) (x0 on problem p) solved on the coarse grid through the
    balance continuation (refine.through_balance) with the box-below-chin rows released,
    then in full, resampled onto fine (the kinematic x if the continuation failed)."""
    first = []

    def balanced(p):
        x_kin = guess_on(p)
        h = through_balance(p, params, x_kin, ubg=released_chin(p))
        first.append(h)
        return (h.x, (h.lam_x, h.lam_g)) if h.success else x_kin

    return coarse_first(fine, lambda: transition_of(skel, settings, kind, True), params, balanced, first), first


def _note_first_solves(t: PhaseOutcome, first: list, settings, kind: str) -> None:
    """Fold a cold start's first solves (_coarse_balanced) into t's result."""
    if first:
        n = min(coarse_numerics(transition_numerics(kind, settings.numerics)).n_samples, t.problem.layout.n_samples)
        t.result = with_first_solve(t.result, first, f"{RELAXED}, on {n} samples")


def _flat_start_primal(skel, settings, lift: PhaseOutcome, params: dict):
    """A guess() for the heel-landing start: the primal point of the nearest stored flat
    start (the same layout; from the kinematic guess it ended infeasible, from the flat
    seed's multipliers on a poor optimum: docs/findings/carrying.md), else (no seeds) of
    the flat start solved for these inputs, from the flat carrying step."""
    flat = transition_of(skel, settings, "start")
    seed = nearest("transition_start", flat, params)
    if seed is not None:
        return lambda: seed.x.copy()

    def solved_flat():
        thesis = deliver_mid.flat_settings(settings)
        return _start_transition(skel, thesis, lift, solve_carry(skel, thesis.carry()))[0].result.x.copy()

    return solved_flat


def _stop_and_unload(skel, settings, lift: PhaseOutcome, carry: PhaseOutcome, with_unload: bool = True) -> tuple[PhaseOutcome, PhaseOutcome | None, float]:  # noqa: E501
    """Transition 2 and the unload, in the carrying step's frame (solve_delivery shifts them
    by where the walk puts that frame, which the start transition decides).

    The stop starts from the right-leading state after N steps (mirrored if N is odd); it is
    solved in the carrying step's frame (so its inputs, and its seed, do not depend on N).
    The unload starts standing, feet together, solved with the feet at y = 0 and shifted."""
    if settings.stop_kind == "stop_mid":
        return _stop_from_mid_stance(skel, settings, lift, carry)
    L3 = skel.lengths["foot"]
    kind = settings.stop_kind
    uc0, duc0 = _carry_state_at(carry, settings.stop_from)
    spb = transition_of(skel, settings, kind)
    u_stand = _shifted_u(foot_space_of(skel, lift.motion.q[-1])[0], uc0[6] - L3)
    feet2 = {"r": (None, None), "l": (0.0 if kind == "stop_flat" else TOE_OFF, 1.0)}
    box_mass = settings.weight / skel.gravity
    row = int(np.argmin(np.abs(carry.motion.time - settings.stop_from * carry.result.duration)))
    ceiling = box_ceiling(carry.motion, row)
    params = {
        "box_mass": box_mass,
        "ankle_y": [0.0, 0.0],
        "u0": uc0,
        "du0": duc0,
        "box_ceiling": ceiling,
    }

    def kinematic(p):
        """The kinematic guess (its balanced coarse solve starts the full one with ten times
        fewer iterations: docs/findings/performance.md)."""
        return walking_guess(skel, p, uc0, u_stand, feet2, (0.0, 0.0), STOP_GUESS_DURATION[kind],
                             velocities=(duc0, np.zeros(14)))

    guess, first = _coarse_balanced(skel, settings, kind, spb, params, kinematic)
    t2, _ = _solve_transition(skel, settings, kind, params, guess, "transition_2")
    _note_first_solves(t2, first, settings, kind)
    t2.motion = shift_motion(t2.motion, 0.0, settings.steps % 2 == 1, "transition_2")
    feet_y = float(uc0[6] - L3)
    if not with_unload:
        return t2, None, feet_y
    q_stand = t2.motion.q[-1].copy()
    q_stand[0] -= feet_y
    unload = solve_lift(skel, settings.unload(), phase="unload", start_state=(q_stand, np.zeros(14)))
    unload.motion = shift_motion(unload.motion, feet_y, False, "unload")
    return t2, unload, feet_y


def _stop_from_mid_stance(skel, settings, lift: PhaseOutcome, mid: PhaseOutcome) -> tuple[PhaseOutcome, PhaseOutcome, float]:  # noqa: E501
    """Transition 2 from the mid-stance step ('stop_mid': C2 from the step, ending still)
    and the unload starting still on its last forces; as _stop_and_unload. Cold, the stop
    starts from the kinematic guess after the step (deliver_mid.stop_mid_guess), solved on
    the coarse grid first (_coarse_balanced)."""
    params = deliver_mid.stop_mid_params(mid, settings.weight / skel.gravity)
    u_stand = foot_space_of(skel, lift.motion.q[-1])[0]
    pb = transition_of(skel, settings, "stop_mid")
    guess, first = _coarse_balanced(skel, settings, "stop_mid", pb, params,
                                    lambda p: deliver_mid.stop_mid_guess(skel, p, mid, u_stand))
    t2, _ = _solve_transition(skel, settings, "stop_mid", params, guess, "transition_2")
    _note_first_solves(t2, first, settings, "stop_mid")
    t2.extra = {"braking_step": first_step(pb, t2.result.x)}
    t2.extra["braking_step_m"] = t2.extra["braking_step"] * params["step_length"]
    t2.motion = shift_motion(t2.motion, 0.0, settings.steps % 2 == 1, "transition_2")
    feet_y = float(foot_space_of(skel, t2.motion.q[-1])[0][6] - skel.lengths["foot"])
    q_stand = t2.motion.q[-1].copy()
    q_stand[0] -= feet_y
    unload = solve_lift(skel, settings.unload(), phase="unload", start_state=(q_stand, np.zeros(14)),
                        start_forces=_last_forces(t2.motion))
    unload.motion = shift_motion(unload.motion, feet_y, False, "unload")
    return t2, unload, feet_y


def _last_forces(m: Motion) -> np.ndarray:
    """(12,) contact forces of m's last sample in body-plus-box weights: what the next phase
    starts on (a C2 join)."""
    weight = (m.skeleton.total_mass + m.box_mass[-1]) * m.skeleton.gravity
    return m.f_contact[-1] / weight


def released_chin(p: CompiledPhase) -> np.ndarray:
    """p's upper constraint bounds with the box-below-chin rows released (a cold start's
    first solve: from a kinematic guess that carries the box past the chin)."""
    ubg = p.ubg.copy()
    ubg[np.array(p.g_names) == "box_below_chin"] = np.inf
    return ubg


def _shifted_u(u: np.ndarray, dy: float) -> np.ndarray:
    v = u.copy()
    v[[0, 6, 10]] += dy
    return v


def boundary_mismatch(parts: list[Motion]) -> list[dict]:
    """At each boundary between consecutive parts, between the last sample of one and the
    first of the next: the largest |q|, |qd| and |qdd| difference (m or rad; per s; per s^2)
    and which DOF has the qdd one, the largest contact-force difference in body-plus-box
    weights, and the largest actuated-torque difference (N m) and its DOF (issue 15,
    item 3: C2 joins need qdd within 1e-6 and forces within 0.01 weights)."""
    out = []
    for a, b in zip(parts[:-1], parts[1:], strict=True):
        dqdd = np.abs(a.qdd[-1] - b.qdd[0])
        dtau = np.abs(a.tau[-1, 3:] - b.tau[0, 3:])
        weight = (a.skeleton.total_mass + a.box_mass[-1]) * a.skeleton.gravity  # N
        out.append(
            {
                "from": str(a.phase[-1]),
                "to": str(b.phase[0]),
                "q": float(np.max(np.abs(a.q[-1] - b.q[0]))),
                "qd": float(np.max(np.abs(a.qd[-1] - b.qd[0]))),
                "qdd": float(dqdd.max()),
                "qdd_dof": DOF_NAMES[int(np.argmax(dqdd))],
                "force_bw": float(np.max(np.abs(a.f_contact[-1] - b.f_contact[0])) / weight),
                "tau": float(dtau.max()),
                "tau_dof": DOF_NAMES[3 + int(np.argmax(dtau))],
            }
        )
    return out
