"""Carrying (thesis chapter 5): one walking step with the box, repeated by symmetry.

The step runs from right heel strike (s = 0) to left heel strike (s = 1), T = step length /
speed. Contact schedule (fractions of the step, on spline knots):

    right (leading)   flat [0, 0.7], heel off pivoting on the ball [0.7, 1]
    left (trailing)   pivoting on the ball [0, 0.2] (push-off), swing (0.2, 1), lands at 1

Double support is the first 20% of the step (10% of the gait cycle per double support,
as in normal walking). Symmetry: at s = 1 the legs have swapped roles, the upper body
repeats and the body has advanced by one step length, in positions, velocities and
contact forces (and in the upper-body accelerations); the next step is the
mirror image. The box offset from the pelvis point
(d forward, h up) is a design variable: the hand holds it within BOX_BAND of that offset.
The box is carried, not swung: it keeps its orientation (the forearm's absolute angle
phi, a third design variable) for the whole step, exactly, as two hands holding a box do.
Without this the 2-D model, whose single arm chain has one redundant DOF for a hand
position, swings the elbow by ~100 deg per step to trade angular momentum with the legs.
Objective: eq 5.1 (normalised dynamic effort) plus c_j times the leg joints' discomfort
(eq 6.1's term about the standing posture, legs straight) plus the force regularisation;
CarrySettings.discomfort = c_j, default C_DISCOMFORT_CARRY = 0.1 (the transitions use 1,
which here makes a shuffle); 0 is eq 5.1 alone. Why (80 N, 1.2 m/s, from the automatic
guess, measured with the pelvis and trunk free): effort alone converges to a
high-stepping local optimum (effort 0.099, swing-knee flexion 87 deg, hip range 93 deg;
normal walking 60-65 and 40-45), a knee flexed in swing costing the torque-squared effort
nothing. With c_j = 0.1 IPOPT finds a step of lower
effort (0.085) with a 49 deg swing knee and an 82 deg hip range; c_j = 0.03 gives 56 deg
at 0.084, but from its steps the start transition fails at 100 and 120 N (IPOPT:
restoration failed); 0.2 gives 43 deg and 1.0 a 23 deg shuffle.
Upper body: the pelvis pitch stays within PELVIS_ROCK and the trunk's absolute pitch
within TRUNK_ROCK of their heel-strike values (ranges <= 4 and 5 deg, as in normal
walking; their means are free). Without them the nearly free spine rocks the pelvis by
20-25 deg and pitches the trunk at ~130 deg/s at heel strike, a step that the start
transition cannot reach from standing at 1.0 and 1.3 m/s.
Step length: by default the step dynamically similar to normal walking for this model's
0.778 m legs (default_step_length: 0.54 m at 1.2 m/s). With the adult fit used before
(0.65 m at 1.2 m/s, 0.84 leg lengths here) the stance knee crouched to 51 deg in loading
and the hip range was 73 deg (80 N, 1.2 m/s); at 0.54 m they are 42 and 58 deg (a
second local optimum, 34 and 59 deg, costs 5% more: 0.0833 vs 0.0795). The start
transition reaches so short a step only as two steps (tasks/transition.py).
What none of this changes: the swing leg lands with the knee flexed ~24 deg (normal ~5)
and the stance knee flexes further in loading (~42 deg at 1.2 m/s; normal 15-20). It is
the effort's optimum here, not a bad basin (from a step solved with the stance knee capped
at 30 deg IPOPT returns to it), nor the ankle's 20 deg dorsiflexion limit (35 deg gives
the same) nor the force regularisation (1e-4 gives the same) nor the resolution (20 knot
intervals: 43 deg) nor a penalty on joint power (the same knee). Nor is it the missing
impact: with a rigid, inelastic touch-down allowed at heel strike (impulses at the landing
foot within the friction cone and dissipative, the foot at rest after them; prototype at
0.65 m), IPOPT returns to the same step with zero impulse; with a heel rocker allowed (the
foot landing on its heel and rolling about it over [0, 0.1] or [0, 0.2]) it lands flat
anyway, at 3-8% more objective. Bounding the stance knee instead (80 N, 1.2 m/s, 0.54 m):
at 20 deg the knee profile takes the normal shape (loading 20, pre-swing 35, swing 68,
landing 15 deg) but the objective rises by 58%, the peak vertical GRF from 1113 to 1444 N,
the knee extension torque from 143 to 236 N m and the elbow torque from 50 to 92 N m, and
the 1.4 m/s step has no solution (at 25 deg: +26%, and none at 1.4 m/s either). The
crouch is how this model (torque-driven, rigid feet, no tendons) walks at least effort,
and forcing the normal knee makes its kinetics less human, so the step is not bounded.
Also ruled out (80 N, 1.2 m/s, from the seed): the box (1 N: 43 deg); a metabolic-like
cost of joint work (positive work / 0.25 + negative / 1.2, c_w = 0.3: 41 deg, effort
+38%); a longer double support (toe-off at 0.3: 45 deg, objective 0.122 against 0.0795);
the trailing heel raised by >= 15 or 30 deg at opposite heel strike (44 and 48 deg); the
landing knee held at <= 15 or 8 deg (it flexes to 39-40 deg in loading anyway, for 14 and
74% more objective); a penalty on joint accelerations (48 deg). The mechanism: the leading
leg lands with the knee bent ~23 deg while the trailing one stays straight (knee at 5 deg,
ankle at its dorsiflexion limit) through double support, the reverse of people, and the
stance vertical GRF sinks to 0.39 body weights just before heel strike, where people
push off at ~1.1. Effort alone from the seed (c_j = 0) gives a 58 deg swing knee (near
normal) with the same 43 deg stance knee.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np

from deliversim.cli_errors import UsageError
from deliversim.model.skeleton import Skeleton
from deliversim.motion.bspline import fit
from deliversim.motion.motion import Motion, concatenate
from deliversim.motion.shift import shift_motion
from deliversim.tasks.contact import box_clear_of_body
from deliversim.tasks.coordinates import foot_space_map, foot_space_of
from deliversim.tasks.discomfort import discomfort
from deliversim.tasks.gait import (
    MIRROR_U,
    apply_schedule,
    boundary_equal,
    contact_mask,
    end_entries,
    end_values,
    mirror_forces,
    mirror_u,
)
from deliversim.tasks.lift import PhaseOutcome, SolveFailedError
from deliversim.tasks.posture import reach_posture
from deliversim.tasks.problem import CompiledPhase, PhaseProblem
from deliversim.tasks.seeds import solve_from_seed_or_guess, with_first_solve
from deliversim.tasks.settings import WEIGHT_RANGE, Numerics, _check_range

THESIS_LEG_LENGTH = 0.383 + 0.395  # m, thigh + shank (Table 2.2): the hip height (the ankle is at floor level)
GRAVITY = 9.81  # m/s^2
SPEED_RANGE = (0.3, 2.0)  # m/s; above ~2 m/s people run (walk-run transition)
STEP_RANGE = (0.2, 1.0)  # m, step length (the default is 0.24 m at 0.3 m/s)
# steps/min. The default step at the walk-run transition (Froude number 0.5, ~1.95 m/s for
# these legs) is a cadence of 163: shorter legs step faster.
CADENCE_RANGE = (60.0, 170.0)
TOE_OFF, HEEL_OFF = 0.2, 0.7  # fractions of the step
C_DISCOMFORT_CARRY = 0.1  # c_j of the carrying step (leg joints only; the transitions use 1)
LEG_DOFS = tuple(range(6, 14))
BOX_BAND = 0.03  # m, how far the hand may drift from its mean offset to the pelvis
# Where a box is carried: in front of the trunk, up to shoulder height. Without these bounds
# effort is least with the box held overhead on a straight arm (no elbow or shoulder
# moment), which nobody does with a 0.24 m box. d: forward of the hips; h: above the hips (m).
# The optimum sits at d = 0.20, h = 0.40: the box's centre 5.5 cm above the shoulder (trunk
# link 0.345 m), the hand over the elbow and the box in front of the face. With h <= 0.225
# (the box's top at the shoulders) the step costs 3% more, but the start transition then
# drives the elbow and the shoulder to their torque limits for both 80 and 160 N (issue 4).
BOX_OFFSET_BOUNDS = {"d": (0.20, 0.50), "h": (0.05, 0.40)}
# Pelvis pitch while walking: bounded as in the data file (+-30 deg; the thesis locks it at
# 0, lifting needs it). With effort alone the bound picked the local optimum (0.102 at
# +-30 deg, 0.0795 at +-20, 0.129 at +-15, 0.0887 at +-10), but the start transition from the
# lift's final posture (pelvis at -28 deg) reaches none of the +-10 and +-20 deg steps: their
# spine must leave its 0 deg limit at ~1.6 rad/s at heel strike, which the transition's
# longer knot intervals cannot do within the control-point bounds (IPOPT: locally
# infeasible, end state 3-5 mm short).
PELVIS_TILT_BOUND = np.radians(30.0)
# How far the pelvis pitch may move in a step from its value at heel strike (its mean is
# free): +-2 deg, a range of at most 4 deg, as in normal walking (Winter 1991: ~4 deg). The
# spine torque is nearly free in the normalised effort (Table 2.4's +-500 N m), so without
# this the step rocks the pelvis by 20-25 deg against the spine to widen the hips' reach
# for 2% less objective (80 N, 1.2 m/s, trunk unbounded: 0.1023 vs 0.1043).
PELVIS_ROCK = np.radians(2.0)
# The same for the trunk's absolute pitch (pelvis + spine): normal walking pitches the
# trunk by a few degrees a stride (~3 deg, Thorstensson et al. 1984). Without it the
# trunk pitches forward at ~130 deg/s at heel strike (the spine absorbing the landing),
# which the start transition cannot reach from standing at 1.0 and 1.3 m/s (IPOPT:
# infeasible; with those rates set to 0 it solves).
TRUNK_ROCK = np.radians(2.5)
# The cold start first solves the step with the stance knee capped at this flexion (rad),
# then releases the cap from there, primal and dual (a homotopy in the constraint):
# straight from the kinematic guess IPOPT does not converge in 1500 iterations (80 N,
# 1.2 m/s); through the cap it takes 148 + 44 (788 if released without the multipliers)
# and ends at the same optimum as a restarted uncapped solve (objective 0.1173; a cap at
# 40 or 50 deg ends at 0.1464).
COLD_STANCE_KNEE_CAP = np.radians(30.0)
NO_CAP = np.pi  # beyond the knee's range (120 deg): the constraint is inactive


def default_step_length(speed: float, leg_length: float = THESIS_LEG_LENGTH) -> float:
    """Step length (m) at a walking speed (m/s) for legs of leg_length (m, hip height):
    Alexander's dynamic similarity of walking, stride = 2.3 leg Fr^0.3 with the Froude
    number Fr = v^2 / (g leg) (Alexander 1984), halved for a step. For this model's
    0.778 m legs: 0.49 / 0.54 / 0.60 m at 1.0 / 1.2 / 1.4 m/s (cadences of 123, 133 and
    141 steps/min); for 0.92 m adult legs it gives the 0.61 m of normal walking at 1.2 m/s.
    The adult fit used before (0.35 + 0.25 v, Grieve & Gear 1966: 0.65 m at 1.2 m/s) is
    0.84 leg lengths here, a long step for these legs, and the stance knee crouched to
    51 deg in loading with a 73 deg hip range (80 N, 1.2 m/s)."""
    froude = speed**2 / (GRAVITY * leg_length)
    return 1.15 * leg_length * froude**0.3


def carry_numerics() -> Numerics:
    """13 control points (10 knot intervals: events at 0.2 and 0.7 on knots), 21 samples.

    The force regularisation is 1e-2 (1e-4 for the lift): double support leaves the split
    between the feet flatter than in a lift, and IPOPT needed 116 instead of 240-380
    iterations with it on the baseline step. The legs are checked against overstretching at
    the quarter points between samples (deliversim.tasks.problem)."""
    return Numerics(n_ctrl=13, n_samples=21, force_regularisation=1e-2, max_iter=1500, checks_per_interval=3)


@dataclass(frozen=True)
class CarrySettings:
    """One carrying step: speed (m/s), step length (m; None = default_step_length), box
    weight (N), discomfort = c_j, the weight of the legs' joint discomfort (0: effort only)."""

    speed: float = 1.2
    weight: float = 80.0
    step_length: float | None = None
    discomfort: float = C_DISCOMFORT_CARRY
    numerics: Numerics = field(default_factory=carry_numerics)

    @property
    def length(self) -> float:
        return default_step_length(self.speed) if self.step_length is None else self.step_length

    @property
    def duration(self) -> float:
        return self.length / self.speed

    def validate(self) -> CarrySettings:
        _check_range("speed", self.speed, *SPEED_RANGE, "m/s", lo_open=True)
        _check_range("weight", self.weight, *WEIGHT_RANGE, "N")
        _check_range("step length", self.length, *STEP_RANGE, "m")
        _check_range("discomfort weight", self.discomfort, 0.0, 10.0, "")
        cadence = 60.0 * self.speed / self.length
        if not CADENCE_RANGE[0] <= cadence <= CADENCE_RANGE[1]:
            raise UsageError(
                f"speed {self.speed:g} m/s with step length {self.length:g} m is a cadence of "
                f"{cadence:.0f} steps/min; allowed: {CADENCE_RANGE[0]:.0f}-{CADENCE_RANGE[1]:.0f} steps/min"
            )
        return self

    def as_dict(self) -> dict:
        d = asdict(self)
        d["step_length"] = self.length
        return d


def walking_phase(skel: Skeleton, numerics: Numerics, free_duration: bool = False, n_extra: int = 3) -> PhaseProblem:
    """A PhaseProblem in foot-space coordinates with the box extras (d, h, phi) and
    n_extra - 3 more design variables of the task after them."""
    return PhaseProblem(skel, numerics, foot_space_map(skel), free_duration=free_duration, n_extra=n_extra)


def hold_box(pb: PhaseProblem, band: bool = True) -> None:
    """The box clear of the body at every sample; with band, the hand also within BOX_BAND
    of pelvis + (d, h) and the box level at the forearm angle phi for all time (extras
    d, h, phi). Without band (transitions, where the box moves between two carrying
    postures) the extras are unused and fixed to 0."""
    box_clear_of_body(pb)
    start = pb.layout.slices()["extra"].start
    sl = slice(start, start + 3)  # (d, h, phi); a task may add extras after them
    if not band:
        pb.lbx[sl] = pb.ubx[sl] = 0.0
        return
    rel = pb.pos("hand") - pb.pos("pelvis")
    d, h, phi = pb.extra[0], pb.extra[1], pb.extra[2]
    pb.lbx[sl] = [BOX_OFFSET_BOUNDS["d"][0], BOX_OFFSET_BOUNDS["h"][0], -np.pi]
    pb.ubx[sl] = [BOX_OFFSET_BOUNDS["d"][1], BOX_OFFSET_BOUNDS["h"][1], np.pi]
    # Planar chain: the forearm's absolute rotation is -(rot + spine + shoulder + elbow) up to
    # a constant, linear in the control points, so holding it constant there holds it for all
    # time (the spline is a convex combination of its control points).
    pb.equal("box_level", ca.sum2(pb.C[:, 2:6]) - phi)
    pb.constrain("box_offset_y", rel[:, 0] - d, -BOX_BAND, BOX_BAND)
    pb.constrain("box_offset_z", rel[:, 1] - h, -BOX_BAND, BOX_BAND)


@lru_cache(maxsize=4)
def carry_problem(skel: Skeleton, numerics: Numerics) -> CompiledPhase:
    """The compiled step. Parameters: duration, box_mass, ankle_y (unused), step_length,
    discomfort_weight (c_j), stance_knee_cap (rad: bound on the right knee's flexion while its
    foot is flat; NO_CAP except in the first solve of a cold start)."""
    pb = walking_phase(skel, numerics)
    L = pb.param("step_length")
    c_j = pb.param("discomfort_weight")
    right = apply_schedule(pb, "r", [(0.0, HEEL_OFF, "flat"), (HEEL_OFF, 1.0, "pivot")], 0.0)
    left = apply_schedule(pb, "l", [(0.0, TOE_OFF, "pivot"), (TOE_OFF, 1.0, "swing")], -L)
    left[-1, :] = True  # touch-down at s = 1 (flat there, by symmetry with the right at s = 0)
    pb.set_force_bounds(contact_mask(right, left))
    u0, u1, du0, du1 = end_values(pb)
    shift = ca.DM.zeros(14)
    shift[0] = 1.0
    shift[6], shift[10] = 1.0, 1.0  # ball_y of both legs
    n = pb.layout.n_ctrl
    m = MIRROR_U
    boundary_equal(
        pb,
        "symmetry_q",
        u1 - (mirror_u(u0) + L * shift),
        [end_entries(n, j, "q1") + end_entries(n, m[j], "q0") for j in range(14)],
    )
    boundary_equal(
        pb,
        "symmetry_qd",
        du1 - mirror_u(du0),
        [end_entries(n, j, "d1") + end_entries(n, m[j], "d0") for j in range(14)],
    )
    # Upper-body (spine, shoulder, elbow) accelerations repeat too, so the arm torques are
    # continuous from one step to the next (without it the optimum jerks the arm at heel
    # strike, where the steps join). Not for the feet: a swing foot that must also land
    # with zero acceleration would sit on the floor for the last knot interval.
    # The pelvis stays free: with positions, velocities and forces periodic, the root
    # equations already fix its accelerations.
    dd0 = pb.C[0, 3:6] - 2 * pb.C[1, 3:6] + pb.C[2, 3:6]
    dd1 = pb.C[-1, 3:6] - 2 * pb.C[-2, 3:6] + pb.C[-3, 3:6]
    pb.equal("symmetry_qdd_upper", dd1 - dd0)
    # Forces repeat mirrored; rows where both forces are held at 0 by the schedule are dropped.
    sl = pb.layout.slices()["F"]
    S = pb.num.n_samples
    f_fixed = (pb.lbx[sl] == pb.ubx[sl]).reshape((S, 12), order="F")
    swap = list(range(6, 12)) + list(range(6))
    keep = [k for k in range(12) if not (f_fixed[-1, k] and f_fixed[0, swap[k]])]
    pb.equal("symmetry_grf", (pb.F_scaled[-1, :] - mirror_forces(pb.F_scaled[0, :]))[keep])
    hold_box(pb)
    limit_pelvis_tilt(pb)
    rot = pb.coords.names.index("global_rot")
    pb.constrain("pelvis_rock", pb.C[1:, rot] - pb.C[0, rot], -PELVIS_ROCK, PELVIS_ROCK)
    trunk = pb.C[:, rot] + pb.C[:, rot + 1]  # global_rot + spine
    pb.constrain("trunk_rock", trunk[1:] - trunk[0], -TRUNK_ROCK, TRUNK_ROCK)
    flat = [i for i in range(S) if i / (S - 1) <= HEEL_OFF]  # the right foot flat
    pb.constrain("stance_knee_cap", pb.q[flat, 7] - pb.param("stance_knee_cap"), -np.inf, 0.0)
    pb.add_objective(c_j * discomfort(pb, np.zeros(14), LEG_DOFS))
    return pb.build()


def limit_pelvis_tilt(pb: PhaseProblem, bound: float = PELVIS_TILT_BOUND) -> None:
    """|global_rot| <= bound (rad) for all time (on its control points)."""
    sl = pb.layout.slices()["C"]
    n = pb.layout.n_ctrl
    rows = np.arange(sl.start, sl.stop).reshape(-1, n)[pb.coords.names.index("global_rot")]
    pb.lbx[rows] = np.maximum(pb.lbx[rows], -bound)
    pb.ubx[rows] = np.minimum(pb.ubx[rows], bound)


def _smooth(s):
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def walking_guess(
    skel: Skeleton,
    pb: CompiledPhase,
    u_start: np.ndarray,
    u_end: np.ndarray,
    feet: dict,
    box_rel: tuple[float, float],
    duration: float | None = None,
    more_extra: tuple[float, ...] = (),
) -> np.ndarray:
    """A kinematic first guess in foot-space coordinates.

    u_start, u_end: (14,) foot-space states at s = 0 and 1; pelvis and upper body blend
    between them (smoothstep) with the pelvis 10 cm lower than standing in between.
    feet: side -> (s lift, s land) of a swing (None, None for a foot that stays down; its
    ball blends from start to end otherwise, with a 6 cm arc). box_rel: initial (d, h).
    more_extra: first values of the task's extras after (d, h, phi).
    """
    s = np.linspace(0.0, 1.0, 201)
    b = _smooth(s)[:, None]
    u = u_start + b * (u_end - u_start)
    u[:, 0] = u_start[0] + (u_end[0] - u_start[0]) * s
    u[:, 1] = np.minimum(u[:, 1], -0.10)  # a little knee flexion keeps both legs short of full extension
    for j, side in enumerate(("r", "l")):
        lift, land = feet[side]
        col = 6 + 4 * j
        if lift is None:
            u[:, col : col + 4] = u_start[col : col + 4]
            continue
        w = np.clip((s - lift) / (land - lift), 0.0, 1.0)
        u[:, col] = u_start[col] + (u_end[col] - u_start[col]) * _smooth(w)
        u[:, col + 1] = 0.06 * np.sin(np.pi * w)
        u[:, col + 2] = np.where(
            s < lift,
            u_start[col + 2] + (0.4 - u_start[col + 2]) * s / max(lift, 1e-9),
            0.4 * (1 - w) + u_end[col + 2] * w,
        )
        u[:, col + 3] = np.where(s < lift, 0.0, 0.2 * np.sin(np.pi * w))
    C = fit(u, pb.layout.n_ctrl, s)
    F = np.zeros((pb.layout.n_samples, 12))
    F[:, 1::2] = 1.0 / 6
    phi = float(np.mean(C[:, 2:6].sum(axis=1)))
    return pb.layout.pack(C, F, T=duration, extra=(*box_rel, phi, *more_extra))


def to_walking_motion(skel: Skeleton, r, box_mass: float, phase: str) -> Motion:
    n = r.q.shape[0]
    t = np.linspace(0.0, r.duration, n)
    return Motion(
        skel, t, r.q, r.qd, r.qdd, r.tau, r.f_contact, np.full(n, box_mass), np.array([phase] * n), info={phase: {}}
    )


def solve_carry(
    skel: Skeleton, settings: CarrySettings, x0: np.ndarray | None = None, exclude_seeds: tuple[str, ...] = ()
) -> PhaseOutcome:
    """Solve one carrying step; raises SolveFailedError when IPOPT fails.

    x0: a first guess (size,); None: warm start from the stored seeds (a blend or the
    nearest; none named in exclude_seeds), falling back to the automatic kinematic guess."""
    settings.validate()
    box_mass = settings.weight / skel.gravity
    pb = carry_problem(skel, settings.numerics)
    L = settings.length
    params = {
        "duration": settings.duration,
        "box_mass": box_mass,
        "ankle_y": [0.0, 0.0],
        "step_length": L,
        "discomfort_weight": settings.discomfort,
        "stance_knee_cap": NO_CAP,
    }
    if x0 is not None:
        r = pb.solve(params, x0)
    else:
        capped = []

        def guess():
            """The kinematic guess, solved with the stance knee capped (COLD_STANCE_KNEE_CAP):
            (x, multipliers) of that solve, or the kinematic x if it failed."""
            x_kin = _carry_guess(skel, pb, L, box_mass)
            c = pb.solve(params | {"stance_knee_cap": COLD_STANCE_KNEE_CAP}, x_kin, start="guess")
            capped.append(c)
            return (c.x, (c.lam_x, c.lam_g)) if c.success else x_kin

        r = solve_from_seed_or_guess("carry", pb, params, guess, exclude_seeds)
        if capped:
            cap = np.degrees(COLD_STANCE_KNEE_CAP)
            r = with_first_solve(r, capped[0], f"the stance knee capped at {cap:.0f} deg")
    if not r.success:
        raise SolveFailedError("carry", r)
    out = PhaseOutcome(to_walking_motion(skel, r, box_mass, "carry"), r, pb.build_time, "carry", pb, params)
    out.extra = {
        "box_offset_m": [float(v) for v in r.x[pb.layout.slices()["extra"]][:2]],
        "box_angle_rad": float(r.x[pb.layout.slices()["extra"]][2]),
        "step_length_m": L,
        "speed_m_s": settings.speed,
        "x": r.x,
    }
    return out


def _carry_guess(skel: Skeleton, pb: CompiledPhase, L: float, box_mass: float) -> np.ndarray:
    """The automatic kinematic guess of a step of length L (m)."""
    q_hold, _ = reach_posture(skel, 0.2, 1.0, box_mass)
    ankle = -skel.lengths["foot"]
    u0 = foot_space_of(skel, q_hold)[0]
    u0[0], u0[2] = ankle - L / 2, 0.0
    u0[6:14] = [0.0, 0.0, 0.0, 0.0, -L, 0.0, 0.3, 0.0]
    u1 = u0.copy()
    u1[0] += L
    u1[6:14] = [0.0, 0.0, 0.3, 0.0, L, 0.0, 0.0, 0.0]
    return walking_guess(skel, pb, u0, u1, {"r": (None, None), "l": (TOE_OFF, 1.0)}, (0.25, 0.25))


def mirrored_steps(step: Motion, step_length: float, n: int) -> Motion:
    """n steps from one solved step: step k is shifted k step lengths and mirrored when k is odd."""
    return concatenate([shift_motion(step, k * step_length, k % 2 == 1, "carry") for k in range(n)])
