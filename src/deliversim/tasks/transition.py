"""Transition steps (thesis chapter 6): from standing to the carrying gait and back.

Design variables: the joint profiles (foot-space splines) and the duration T. Objective
eq 6.1: c_e * effort + c_j * joint discomfort, the discomfort being
sum_i int ((q_i - q_hat_i) / (q_i^U - q_i^L))^2 dt over the actuated joints with q_hat the
mean of the initial and final joint angles. C_EFFORT = C_DISCOMFORT = 1 (the thesis gives
no values). With c_j = 0.1 the start step, which must reach walking speed from standing in
one step, flings the swing leg and the arm to their limits for momentum (knee 120 deg, hip
97 deg flexion, shoulder -175 deg; effort 0.119); with 0.3 the knee peaks at 69 deg and
the shoulder still at -169; with 1 at 47 deg (hip 57, shoulder -99) for an effort of
0.201 (80 N, 1.2 m/s; into today's carrying step, whose trunk sways less: knee 43 deg,
effort 0.174). Still, the start step swings the box up to head height and turns it by
~130 deg (shoulder to -149 deg) for momentum: keeping the box's path within 15 cm of its
start and end offsets and its turn within 45 deg costs 26% more effort at 1.2 m/s and
leaves 1.4 m/s without a solution. Reaching walking speed from standing in one step
needs that swing; a two-step gait initiation might not (issue 4).

'start' (lift -> carry): both feet flat at the start; the right foot shifts its weight
off [0, 0.4], swings (0.4, 1) and lands one step length ahead; the left foot stays flat
[0, 0.7] and rises on its ball [0.7, 1]. It starts at the lift's final state and ends
exactly at the carrying step's initial state (positions and velocities).

'stop' (carry -> standing), written for a right-leading state (mirror it for the other):
the right foot stays flat; the left pushes off on its ball [0, 0.2], swings and lands
beside the right one at s = 1, where the body is at rest holding the box.
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

from deliversim.model.skeleton import ACTUATED_DOFS, Skeleton
from deliversim.tasks.carry import TOE_OFF, carry_numerics, hold_box, walking_phase
from deliversim.tasks.discomfort import discomfort
from deliversim.tasks.gait import apply_schedule, boundary_equal, contact_mask, end_entries, end_values, fix_ctrl
from deliversim.tasks.problem import CompiledPhase
from deliversim.tasks.settings import Numerics

C_EFFORT = 1.0
C_DISCOMFORT = 1.0
DURATION_BOUNDS = (0.4, 2.5)  # s, the transition's duration is free within these
# Gait initiation: both feet stay down for the first START_TOE_OFF of the step: standing
# with the feet together, the body must first get its centre of mass moving forward (the
# anticipatory phase of gait initiation, ~0.4-0.6 s in people) before the swing foot
# lifts; with 0.2, as in steady walking, no solution exists. The standing foot's heel
# rises at START_HEEL_OFF, as in steady walking: at 0.8 its flat-footed leg cannot reach
# the carrying step's first posture (IPOPT: locally infeasible, end state 0.7 mm short).
START_TOE_OFF = 0.4
START_HEEL_OFF = 0.7


def transition_numerics() -> Numerics:
    """As for carrying (13 control points, 21 samples, force regularisation 1e-2)."""
    return replace(carry_numerics(), max_iter=1500)


@lru_cache(maxsize=4)
def transition_problem(skel: Skeleton, numerics: Numerics, kind: str) -> CompiledPhase:
    """Compiled transition. Parameters: box_mass, ankle_y (unused), u0, du0 (start state in
    foot-space coordinates and their time derivatives), and for 'start' also u1, du1."""
    pb = walking_phase(skel, numerics, free_duration=True)
    sl = pb.layout.slices()["T"]
    pb.lbx[sl], pb.ubx[sl] = DURATION_BOUNDS
    u0p, du0p = pb.param("u0", 14), pb.param("du0", 14)
    u0, u1, d0, d1 = end_values(pb)
    n = pb.layout.n_ctrl

    def rows(which):
        return [end_entries(n, j, which) for j in range(14)]

    if kind == "start":
        u1p, du1p = pb.param("u1", 14), pb.param("du1", 14)
        right = apply_schedule(pb, "r", [(0.0, START_TOE_OFF, "flat"), (START_TOE_OFF, 1.0, "swing")], u0p[6])
        left = apply_schedule(pb, "l", [(0.0, START_HEEL_OFF, "flat"), (START_HEEL_OFF, 1.0, "pivot")], u0p[10])
        right[-1, :] = True  # lands flat at s = 1 (the carrying step's initial state)
        boundary_equal(pb, "end_state_q", u1 - u1p, rows("q1"))
        boundary_equal(pb, "end_state_qd", d1 - pb.T * du1p, rows("d1"))
    elif kind == "stop":
        right = apply_schedule(pb, "r", [(0.0, 1.0, "flat")], u0p[6])
        left = apply_schedule(pb, "l", [(0.0, TOE_OFF, "pivot"), (TOE_OFF, 1.0, "swing")], u0p[10])
        left[-1, :] = True
        for name in ("ball_z_l", "foot_pitch_l", "toe_pitch_l"):
            fix_ctrl(pb, pb.coords.names.index(name), [n - 1], 0.0)
        pb.equal("feet_together", u1[10] - u0p[6])
        boundary_equal(pb, "end_at_rest", d1, rows("d1"))
    else:
        raise ValueError(f"unknown transition kind {kind!r}; allowed: 'start', 'stop'")
    # Start state last: the schedules above have fixed some of its entries already.
    boundary_equal(pb, "start_state_q", u0 - u0p, rows("q0"))
    boundary_equal(pb, "start_state_qd", d0 - pb.T * du0p, rows("d0"))
    pb.set_force_bounds(contact_mask(right, left))
    hold_box(pb, band=False)
    q_hat = 0.5 * (pb.q[0, :] + pb.q[-1, :]).T
    # The builder's objective is the effort (times C_EFFORT = 1) plus the force regularisation.
    pb.add_objective(C_DISCOMFORT * discomfort(pb, q_hat, ACTUATED_DOFS))
    return pb.build()
