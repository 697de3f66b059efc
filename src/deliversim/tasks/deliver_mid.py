"""The delivery's transitions around mid-stance carrying steps (DeliverySettings.join =
'mid_stance'; issue 15, item 3): every walking join C2, the unload's start too.

- The start ('start_mid3' of three steps, or 'start_mid' of two: DeliverySettings.start_steps;
  tasks.transition) runs from the lift's still end to the mid-stance step's first state:
  u, u', u'' and the contact forces equal there.
- The stop ('stop_mid') starts in the mid-stance step's first state (u, u', u'' and forces),
  brakes on the left foot, sets the right beside it and ends still (u' = u'' = 0), both feet
  flat; the unload starts still on the stop's last forces (tasks.lift, start_forces).

A cold start (no seeds) guesses each transition from the solved mid-stance step and the
kinematic guess of tasks.walking_guess (the start: from the lift's rest to the first heel
strike, then the step walked on; the stop: the step to the right's lift-off, then its swing
to the feet together), solved first on the coarse grid through the balance continuation
(tasks.deliver). Measured: docs/findings/smooth_walking.md, "The delivery joined at
mid-stance".
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from deliversim.motion.bspline import basis, fit
from deliversim.tasks.carry import HEEL_ROCKER_END
from deliversim.tasks.gait import MIRROR_U, mirror_forces
from deliversim.tasks.lift import PhaseOutcome
from deliversim.tasks.problem import CompiledPhase
from deliversim.tasks.refine import coarse_numerics
from deliversim.tasks.transition import (
    FIRST_STEP_GUESS,
    MID_INTERVALS,
    START_MID3_RIGHT,
    START_MID_LEFT,
    STEP_INTERVALS,
    STOP_MID_INTERVALS,
    STOP_MID_RIGHT,
    box_ceiling,
    transition_numerics,
    transition_problem,
)
from deliversim.tasks.walking_guess import walking_guess

# The starts on the step's events: kind -> (their events in knot intervals from the first heel
# strike, the same events in the step's (the next steps mirrored in turn), the foot that steps
# first, its schedule). 'start_mid': the left's heel strike, the right's lift-off and heel
# strike, the left's lift-off, the end; 'start_mid3': the right's heel strike at 16 as the
# step's mirrored right heel strike at 15, then on to the end.
START_GUESS_EVENTS = {"start_mid": ((16, 18, 25, 27, 30), (5, 7, 15, 17, 20), "l", START_MID_LEFT),
                      "start_mid3": ((16, 18, 25, 27, 35, 37, 40), (15, 17, 25, 27, 35, 37, 40), "r", START_MID3_RIGHT)}


def state_at(step: PhaseOutcome, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(u, du/dt, d2u/dt2) (14,) each and the contact forces (12,, body-plus-box weights) of
    a solved carrying step at fraction s of it (the forces at the nearest sample)."""
    lay = step.problem.layout
    v = lay.unpack(step.extra["x"])
    N0, N1, N2 = basis(lay.n_ctrl, np.array([s]))
    T = step.result.duration
    k = int(round(s * (lay.n_samples - 1)))
    return (N0 @ v["C"])[0], (N1 @ v["C"])[0] / T, (N2 @ v["C"])[0] / T**2, np.asarray(v["F"][k])


def _walk(step: PhaseOutcome, tau: np.ndarray, shift: float) -> tuple[np.ndarray, np.ndarray]:
    """The mid-stance step walked on: u (len(tau), 14) and the forces (len(tau), 12) at tau
    (its knot intervals from 0: the step, then the next ones, every other mirrored), the
    pelvis and both balls shift (m) ahead; the step's own frame at shift = 0."""
    lay = step.problem.layout
    v = lay.unpack(step.extra["x"])
    L = step.extra["step_length_m"]
    tau = np.asarray(tau, float)
    n_step = np.maximum(np.ceil(tau / STEP_INTERVALS) - 1, 0).astype(int)  # which step: 0, 1, ...
    second = n_step % 2 == 1  # the mirrored ones
    s = (tau - n_step * STEP_INTERVALS) / STEP_INTERVALS
    u = basis(lay.n_ctrl, s)[0] @ v["C"]
    u[second] = u[second][:, list(MIRROR_U)]
    u[:, [0, 6, 10]] += shift + L * n_step[:, None]
    s_f = np.linspace(0.0, 1.0, lay.n_samples)
    F, Fm = np.asarray(v["F"]), mirror_forces(np.asarray(v["F"]))
    forces = np.stack([np.where(second, np.interp(s, s_f, Fm[:, j]), np.interp(s, s_f, F[:, j])) for j in range(12)], 1)
    return u, forces


def _joined(pb: CompiledPhase, n_intervals: int, split: float, before, after, T: float, extra) -> np.ndarray:
    """pb's decision vector from two pieces of motion meeting at knot interval split (of
    n_intervals): before(k) and after(k) return (u (len(k), 14), forces (len(k), 12)) at
    knot intervals k; the splines fitted to 1001 points with the end values and slopes kept
    (the ends are the phase's boundary states), the forces taken at the samples."""
    k = np.linspace(0.0, n_intervals, 1001)
    k_s = np.linspace(0.0, n_intervals, pb.layout.n_samples)
    a, a_s = k <= split, k_s <= split
    u = np.concatenate([before(k[a])[0], after(k[~a])[0]])
    F = np.concatenate([before(k_s[a_s])[1], after(k_s[~a_s])[1]])
    n = pb.layout.n_ctrl
    C = fit(u, n, k / n_intervals)
    # A clamped cubic spline on uniform knots h apart: u(0) = C0, u'(0) = 3 (C1 - C0) / h.
    h, ds = 1.0 / (n - 3), k[1] / n_intervals
    C[0], C[-1] = u[0], u[-1]
    C[1], C[-2] = u[0] + h / 3 * (u[1] - u[0]) / ds, u[-1] - h / 3 * (u[-1] - u[-2]) / ds
    return pb.layout.pack(C, F, T=T, extra=extra)


def _kinematic_piece(skel, pb: CompiledPhase, u0, u1, du0, du1, feet: dict, T: float, k0: float, k1: float,
                     more_extra=()):
    """A walking_guess from (u0, du0) to (u1, du1) (per s) over T s as a piece for _joined on
    knot intervals [k0, k1], and its extras."""
    v = pb.layout.unpack(walking_guess(skel, pb, u0, u1, feet, (0.0, 0.0), T, more_extra, velocities=(du0, du1),
                                       swing_velocities=True))

    def piece(k):
        s = (np.asarray(k) - k0) / (k1 - k0)
        return basis(pb.layout.n_ctrl, s)[0] @ v["C"], np.repeat(np.asarray(v["F"])[:1], len(s), axis=0)

    return piece, np.asarray(v["extra"])


def start_mid_guess(skel, pb: CompiledPhase, mid: PhaseOutcome, params: dict, kind: str = "start_mid") -> np.ndarray:
    """A cold guess of start `kind` ('start_mid', 'start_mid3') on pb (its parameters params):
    the kinematic guess (tasks.walking_guess) from the lift's rest to the first foot's heel
    strike, the first step FIRST_STEP_GUESS, then the mid-stance step walked on (the next steps
    mirrored in turn), warped event to event onto the start's knot intervals
    (START_GUESS_EVENTS)."""
    events, step_events, side, leg = START_GUESS_EVENTS[kind]
    heel = events[0]
    L = params["step_length"]
    h = mid.result.duration / STEP_INTERVALS
    walked_steps = step_events[-1] / STEP_INTERVALS  # steps the walked motion covers to the end
    shift = float(params["u1"][0] + FIRST_STEP_GUESS * L - state_at(mid, 0.0)[0][0]) - walked_steps * L

    def walked(k):
        return _walk(mid, np.interp(k, events, step_events), shift)

    T0 = heel * h
    u_heel = walked(np.array([heel]))[0][0]
    other = "r" if side == "l" else "l"
    feet = {side: (leg[1][1] / heel, 1.0), other: (None, None)}  # the first foot lifts at 8
    first, extra = _kinematic_piece(skel, pb, np.asarray(params["u0"]), u_heel, np.asarray(params["du0"]),
                                    walked_velocity(mid, step_events[0]), feet, T0, 0, heel, (FIRST_STEP_GUESS,))
    T = T0 + (step_events[-1] - step_events[0]) * h
    return _joined(pb, MID_INTERVALS[kind], heel, first, walked, T, extra)


def walked_velocity(mid: PhaseOutcome, tau: float) -> np.ndarray:
    """du/dt (14,) of the mid-stance step walked on at its knot interval tau (mirrored in
    every other step)."""
    n_step = max(int(np.ceil(tau / STEP_INTERVALS)) - 1, 0)
    du = state_at(mid, (tau - n_step * STEP_INTERVALS) / STEP_INTERVALS)[1]
    return du[list(MIRROR_U)] if n_step % 2 else du


def stop_mid_guess(skel, pb: CompiledPhase, mid: PhaseOutcome, u_stand: np.ndarray) -> np.ndarray:
    """A cold guess of 'stop_mid' on pb: the mid-stance step to the right's lift-off, then
    the kinematic guess (tasks.walking_guess) of the right's swing to the feet together
    (u_stand: the lift's standing state, feet at y = 0) and the rest, still."""
    n_off, n_down = STOP_MID_RIGHT[2][0], STOP_MID_RIGHT[2][1]  # the right lifts off, sets down
    h = mid.result.duration / STEP_INTERVALS
    u_off, du_off = state_at(mid, n_off / STEP_INTERVALS)[:2]
    u_end = u_stand.copy()
    u_end[[0, 6, 10]] += u_off[10] - u_stand[10]  # both balls at the left's
    # The swing to the feet together and the rest as long as the step's swing (a longer
    # rest slowed the coarse first solve: docs/findings/smooth_walking.md, "Its cold path").
    T1 = (n_down - n_off) * h
    braking = (u_off[10] - state_at(mid, 0.0)[0][6]) / mid.extra["step_length_m"]  # where the left landed
    rest, extra = _kinematic_piece(skel, pb, u_off, u_end, du_off, np.zeros(14),
                                   {"r": (0.0, (n_down - n_off) / (STOP_MID_INTERVALS - n_off)), "l": (None, None)},
                                   T1, n_off, STOP_MID_INTERVALS, (braking,))
    return _joined(pb, STOP_MID_INTERVALS, n_off, lambda k: _walk(mid, k, 0.0), rest, n_off * h + T1, extra)


def start_mid_params(params_heel: dict, mid: PhaseOutcome, frame_shift: float) -> dict:
    """The 'start_mid' parameters: the heel start's (from the lift) with the end state the
    mid-stance step's first (u1, du1, ddu1 at a first step of 0, frame_shift m ahead) and its
    forces there (F1)."""
    u1, du1, ddu1, F1 = state_at(mid, 0.0)
    u1 = u1.copy()
    u1[[0, 6, 10]] += frame_shift
    return params_heel | {"u1": u1, "du1": du1, "ddu1": ddu1, "F1": F1}


def stop_mid_params(mid: PhaseOutcome, box_mass: float) -> dict:
    """The 'stop_mid' parameters: the mid-stance step's first state (u0, du0, ddu0) and
    forces (F0), in its own frame."""
    u0, du0, ddu0, F0 = state_at(mid, 0.0)
    return {
        "box_mass": box_mass,
        "ankle_y": [0.0, 0.0],
        "u0": u0,
        "du0": du0,
        "ddu0": ddu0,
        "F0": F0,
        "step_length": mid.extra["step_length_m"],
        "box_ceiling": box_ceiling(mid.motion, 0),
    }


def problems(skel, settings) -> list[CompiledPhase]:
    """The solvers a mid-stance delivery uses besides the lift's, the unload's and the
    heel-strike step's (tasks.deliver.prepare): the mid-stance step, both mid transitions."""
    from deliversim.tasks.carry_midstance import mid_stance_problem

    c = settings.carry()
    return [
        mid_stance_problem(skel, c.numerics, c.rocker_end, c.toe_roll, np.radians(c.pelvis_tilt)),
        *(transition_of(skel, settings, k) for k in (settings.start_kind, "stop_mid")),
    ]


def flat_settings(settings):
    """The same delivery with flat landings and heel-strike joins (its stop guesses ours)."""
    from deliversim.tasks.carry import HEEL_STRIKE_TOE_ROLL

    return replace(settings, landing="flat", join="heel_strike", toe_roll=min(settings.toe_roll, HEEL_STRIKE_TOE_ROLL))


TRANSITION_TOE_ROLL = 0.1  # the longest toe roll of the mid-stance transitions' push-offs (steps of 0.1)


def transition_of(skel, settings, kind: str, coarse: bool = False) -> CompiledPhase:
    """The compiled transition `kind` of a delivery (DeliverySettings: its walking numerics
    and, in the mid-stance kinds, its toe roll up to TRANSITION_TOE_ROLL and heel roll-down; the heel-strike kinds push
    off on the ball and roll down as the thesis's); coarse: on refine.coarse_numerics's
    grid, for a cold start's first solve."""
    num = transition_numerics(kind, settings.numerics)
    mid = kind in MID_INTERVALS
    # Their push-offs roll at most TRANSITION_TOE_ROLL: rolling over the double support the
    # start's push-off held the toes at their strength (docs/findings/carrying.md, "Rolling off
    # the toes through the double support").
    roll = min(settings.toe_roll, TRANSITION_TOE_ROLL)
    roll, rocker = (roll, settings.rocker_end) if mid else (0.0, HEEL_ROCKER_END)
    return transition_problem(skel, coarse_numerics(num) if coarse else num, kind, roll, rocker)
