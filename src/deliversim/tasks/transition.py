"""Transition steps (thesis chapter 6): from standing to the carrying gait and back.

Design variables: the joint profiles (foot-space splines), the duration T and, starting,
the length of the first step. The box stays below the carrying ceiling (BOX_CEILING). Objective
eq 6.1: c_e * effort + c_j * joint discomfort, the discomfort being
sum_i int ((q_i - q_hat_i) / (q_i^U - q_i^L))^2 dt over the actuated joints with q_hat the
mean of the initial and final joint angles. C_EFFORT = C_DISCOMFORT = 1 (the thesis gives
no values). With c_j = 0.1 the one-step start of earlier versions flung the swing leg and
the arm to their limits for momentum (knee 120 deg, hip 97 deg flexion, shoulder
-175 deg); with 1 it still swung the box up to head height and turned it by ~130 deg
(shoulder to -149 deg), and it found no solution at all into the dynamically similar
0.54 m carrying step (tasks/carry.py).

'start' (lift -> carry) is a gait initiation of two steps (START_LEFT, START_RIGHT below):
both feet flat at the start, the left foot makes a first step whose length is a design
variable (FIRST_STEP_BOUNDS: 0.6-1.0 carrying-step lengths), then the right swings past it
and lands one carrying step ahead. It starts at the lift's final state and ends exactly at
the carrying step's initial state (positions and velocities). At 80 N, 1.2 m/s: 1.13 s,
effort 0.121 (objective 0.250; 0.302 with the first step fixed at 0.8 as before), the
first step at its 0.6 bound (0.33 m), the box held in front of the chest (shoulder flexion
at most 68 deg), knees up to 56 deg. The first step lengthens with the speed (0.65 step
lengths at 1.3 m/s, 0.75 at 1.4 m/s). Known limits: the hips reach their 167 N m torque
limit (Table 2.4) at the foot events, and the torques jump at the events and at the last
sample, where the transition's accelerations are free (the elbow to 59 N m at 80 N,
1.2 m/s; with the first step fixed at 0.8 it was 86 N m). Matching the upper body's
accelerations at the join (tried with the fixed first step, from the 80 N seed: 913
iterations, 3.4% more objective) only lowered that transient from 86 to 72 N m, because
the pelvis accelerations and the contact forces still jump; so it is not imposed. From
1.3 m/s on the elbow is at its torque limit at the last sample, and the objective rises
steeply (80 N: 0.30 at 1.3, 0.37 at 1.35, 0.63 at 1.4 m/s, the hips at their limits too);
at 1.4 m/s and 140 N IPOPT had not converged after 10 minutes of fallbacks.

'stop' (carry -> standing), written for a right-leading state (mirror it for the other):
the right foot stays flat; the left pushes off on its ball [0, 0.2], swings and lands
beside the right one at s = 1, where the body is at rest holding the box.
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

import casadi as ca
import numpy as np

from deliversim.model.skeleton import ACTUATED_DOFS, Skeleton
from deliversim.motion.motion import Motion
from deliversim.tasks.carry import (
    BOX_BAND,
    BOX_OFFSET_BOUNDS,
    CARRY_SAMPLES,
    LANDING_FOOT_COLUMNS,
    TOE_OFF,
    carry_numerics,
    hold_box,
    walking_phase,
)
from deliversim.tasks.discomfort import discomfort
from deliversim.tasks.gait import apply_schedule, boundary_equal, contact_mask, end_entries, end_values, fix_ctrl
from deliversim.tasks.joins import match_acceleration, match_forces
from deliversim.tasks.problem import CompiledPhase, PhaseProblem
from deliversim.tasks.settings import Numerics

C_EFFORT = 1.0
C_DISCOMFORT = 1.0
DURATION_BOUNDS = (0.4, 2.5)  # s, the transition's duration is free within these
# Gait initiation takes two steps, as in people (who reach walking speed in two to three):
# the left foot steps FIRST_STEP carrying-step lengths ahead of the standing feet, then the
# right swings past it to land one carrying step ahead, where the carrying step begins.
# Fractions of the transition (on knots: 20 intervals):
#   left    flat [0, 0.3] (the anticipatory shift of the centre of mass), swing (0.3, 0.6),
#           flat [0.6, 0.9], heel off on its ball [0.9, 1] (the carrying step's trailing foot)
#   right   flat [0, 0.6], heel off on its ball [0.6, 0.7], swing (0.7, 1), lands at 1
# One step cannot do it at the dynamically similar step length (carry.default_step_length):
# from standing to 1.2 m/s in one 0.54 m step IPOPT found no solution (1500-2400
# iterations, root residual 10-24 N, from the guess and from the 0.65 m step's seeds).
START_LEFT = (0.3, 0.6, 0.9)  # left lifts, lands, rises on its ball
START_RIGHT = (0.6, 0.7)  # right rises on its ball, lifts
# The left foot's first step, in carrying-step lengths, is a design variable within these
# bounds (the extra after the box's three; the whole walk after it moves with it). It was
# fixed at 0.8 before: at 80 N, 1.2 m/s the objective is 0.302 there against 0.250 at 0.6
# and 0.251 at 0.5, and from 1.375 m/s on the 0.8 step had no solution while 0.6 solves at
# 1.4 m/s (93 iterations from the 1.35 m/s seed). With a 0.5 lower bound the optimum sat
# on it at 1.0-1.1 m/s; 0.6 keeps the first step a real step (people's first step is
# shorter than their steady ones, but not that short).
FIRST_STEP_BOUNDS = (0.6, 1.0)
# A transition keeps the box (the hand) at most this far above the pelvis point (m): as
# high as the carrying step may hold it (BOX_OFFSET_BOUNDS, BOX_BAND), or where the
# transition starts if that is higher (box_ceiling). Without it the start transition swings
# the box up for momentum above 1.3 m/s: shoulder flexion 95 deg at 1.35 m/s and 134 deg
# at 1.4 m/s (80 N), the box over the head. With it, 69 and 81 deg (the objective at
# 1.4 m/s 0.631 instead of 0.491, the elbow and the hips still at their torque limits).
BOX_CEILING = BOX_OFFSET_BOUNDS["h"][1] + BOX_BAND
FIRST_STEP_GUESS = 0.8  # where the automatic guess puts it (and holds it for a first solve)


def transition_numerics(kind: str) -> Numerics:
    """'stop': as for carrying (13 control points, CARRY_SAMPLES samples, the same force
    regularisation and rate penalties); 'start' (two steps): twice the knot intervals (23
    control points, 2 CARRY_SAMPLES - 1 samples)."""
    num = replace(carry_numerics(), max_iter=1500)
    return replace(num, n_ctrl=23, n_samples=2 * CARRY_SAMPLES - 1) if kind == "start" else num


@lru_cache(maxsize=4)
def transition_problem(skel: Skeleton, numerics: Numerics, kind: str) -> CompiledPhase:
    """Compiled transition. Parameters: box_mass, ankle_y (unused), u0, du0, udd0 (start
    state in foot-space coordinates and their first and second time derivatives), f0 (12,
    N: the contact forces there), and for 'start' also u1, du1, udd1, f1 (the carrying
    step's first state and forces, placed as if the first step had no length: the solution
    puts it first_step(x) further ahead) and step_length (m); last box_ceiling (m, the
    hand's highest height above the pelvis point: box_ceiling())."""
    pb = walking_phase(skel, numerics, free_duration=True, n_extra=4 if kind == "start" else 3)
    sl = pb.layout.slices()["T"]
    pb.lbx[sl], pb.ubx[sl] = DURATION_BOUNDS
    u0p, du0p = pb.param("u0", 14), pb.param("du0", 14)
    u0, u1, d0, d1 = end_values(pb)
    n = pb.layout.n_ctrl

    def rows(which):
        return [end_entries(n, j, which) for j in range(14)]

    if kind == "start":
        u1p, du1p = pb.param("u1", 14), pb.param("du1", 14)
        first_step = pb.extra[3] * pb.param("step_length")  # m
        k = first_step_index(pb)
        pb.lbx[k], pb.ubx[k] = FIRST_STEP_BOUNDS
        ahead = ca.DM.zeros(14)
        ahead[[0, 6, 10]] = 1.0  # the pelvis and both balls
        u1p = u1p + first_step * ahead
        lift, land, heel_off = START_LEFT
        first = apply_schedule(pb, "l", [(0.0, lift, "flat")], u0p[10])
        second = apply_schedule(
            pb, "l", [(lift, land, "swing"), (land, heel_off, "flat"), (heel_off, 1.0, "pivot")], u1p[10]
        )
        left = first | second
        right = apply_schedule(
            pb,
            "r",
            [(0.0, START_RIGHT[0], "flat"), (START_RIGHT[0], START_RIGHT[1], "pivot"), (START_RIGHT[1], 1.0, "swing")],
            u0p[6],
        )
        boundary_equal(pb, "end_state_q", u1 - u1p, rows("q1"))
        boundary_equal(pb, "end_state_qd", d1 - pb.T * du1p, rows("d1"))
        body = [j for j in range(14) if j not in LANDING_FOOT_COLUMNS["r"]]
        match_acceleration(pb, "end_state_qdd", -1, pb.param("udd1", 14), cols=body)
        match_forces(pb, "end_forces", -1, pb.param("f1", 12))
    elif kind == "stop":
        right = apply_schedule(pb, "r", [(0.0, 1.0, "flat")], u0p[6])
        left = apply_schedule(pb, "l", [(0.0, TOE_OFF, "pivot"), (TOE_OFF, 1.0, "swing")], u0p[10])
        for name in ("ball_z_l", "foot_pitch_l", "toe_pitch_l"):
            fix_ctrl(pb, pb.coords.names.index(name), [n - 1], 0.0)
        pb.equal("feet_together", u1[10] - u0p[6])
        boundary_equal(pb, "end_at_rest", d1, rows("d1"))
    else:
        raise ValueError(f"unknown transition kind {kind!r}; allowed: 'start', 'stop'")
    # Start state last: the schedules above have fixed some of its entries already.
    boundary_equal(pb, "start_state_q", u0 - u0p, rows("q0"))
    boundary_equal(pb, "start_state_qd", d0 - pb.T * du0p, rows("d0"))
    match_acceleration(pb, "start_state_qdd", 0, pb.param("udd0", 14))
    match_forces(pb, "start_forces", 0, pb.param("f0", 12))
    pb.set_force_bounds(contact_mask(right, left))
    hold_box(pb, band=False)
    rel = pb.pos("hand")[:, 1] - pb.pos("pelvis")[:, 1]
    pb.constrain("box_ceiling", rel - pb.param("box_ceiling"), -np.inf, 0.0)
    q_hat = 0.5 * (pb.q[0, :] + pb.q[-1, :]).T
    # The builder's objective is the effort (times C_EFFORT = 1) plus the force regularisation.
    pb.add_objective(C_DISCOMFORT * discomfort(pb, q_hat, ACTUATED_DOFS))
    return pb.build()


def box_ceiling(m: Motion, row: int) -> float:
    """The box_ceiling parameter (m) of a transition starting at sample `row` of motion m:
    BOX_CEILING, or the hand's height above the pelvis point there if that is higher."""
    p = m.points()
    return max(BOX_CEILING, float(p["hand"][row, 1] - p["pelvis"][row, 1]))


def first_step_index(pb: PhaseProblem | CompiledPhase) -> int:
    """Where the start transition's first step (fraction of the carrying step) sits in x."""
    return pb.layout.slices()["extra"].start + 3


def first_step(pb: CompiledPhase, x: np.ndarray) -> float:
    """The start transition's first step (fraction of the carrying step) in solution x."""
    return float(x[first_step_index(pb)])
