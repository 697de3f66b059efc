"""The delivery's transitions around mid-stance carrying steps (DeliverySettings.join =
'mid_stance'; issue 15, item 3): every walking join C2, the unload's start too.

- The start ('start_mid', tasks.transition) runs from the lift's still end to the
  mid-stance step's first state: u, u', u'' and the contact forces equal there.
- The stop ('stop_mid') starts in the mid-stance step's first state (u, u', u'' and forces),
  brakes on the left foot, sets the right beside it and ends still (u' = u'' = 0), both feet
  flat; the unload starts still on the stop's last forces (tasks.lift, start_forces).

A cold start builds each transition's guess from solved neighbours: the start from the heel
start ('start_heel') followed by the first half of the heel-strike step, the stop from the
mid-stance step's first half followed by the flat stop, mirrored; both warped event to
event onto the new schedules. Measured: docs/findings/smooth_walking.md, "The delivery
joined at mid-stance".
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from deliversim.motion.bspline import basis, fit
from deliversim.tasks.carry import carry_problem
from deliversim.tasks.carry_midstance import HALF
from deliversim.tasks.gait import MIRROR_U, mirror_forces
from deliversim.tasks.lift import PhaseOutcome
from deliversim.tasks.problem import CompiledPhase
from deliversim.tasks.transition import (
    START_HEEL_ROLL,
    START_LEFT,
    START_MID_INTERVALS,
    START_MID_LEFT,
    START_MID_RIGHT,
    STOP_MID_INTERVALS,
    STOP_MID_RIGHT,
    box_ceiling,
    transition_numerics,
    transition_problem,
)

START_HEEL_INTERVALS = 20  # the heel start's knot intervals (transition_numerics('start_heel'))
STEP_INTERVALS = 10  # the carrying step's


def state_at(step: PhaseOutcome, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(u, du/dt, d2u/dt2) (14,) each and the contact forces (12,, body-plus-box weights) of
    a solved carrying step at fraction s of it (the forces at the nearest sample)."""
    lay = step.problem.layout
    v = lay.unpack(step.extra["x"])
    N0, N1, N2 = basis(lay.n_ctrl, np.array([s]))
    T = step.result.duration
    k = int(round(s * (lay.n_samples - 1)))
    return (N0 @ v["C"])[0], (N1 @ v["C"])[0] / T, (N2 @ v["C"])[0] / T**2, np.asarray(v["F"][k])


def _warp(k_new: np.ndarray, new_events, old_events) -> np.ndarray:
    return np.interp(k_new, new_events, old_events)


def start_mid_guess(pb: CompiledPhase, start_heel: PhaseOutcome, heel_strike: PhaseOutcome, shift: float) -> np.ndarray:
    """A guess of 'start_mid' on pb: the solved heel start (in its carrying frame shift, m)
    followed by the first half of the heel-strike step, warped event to event (the left's
    lift-off, landing and roll, the right's landing) onto START_MID_*'s knot intervals."""
    n0 = START_HEEL_INTERVALS
    old = [0.0, START_LEFT[0] * n0, START_LEFT[1] * n0, (START_LEFT[1] + START_HEEL_ROLL) * n0, n0,
           n0 + HALF * STEP_INTERVALS]
    lift_off, land, flat = (START_MID_LEFT[k][1] for k in (1, 2, 3))
    new = [0, lift_off, land, flat, START_MID_RIGHT[2][1], START_MID_INTERVALS]
    sl, hl = start_heel.problem.layout, heel_strike.problem.layout
    sv, hv = sl.unpack(start_heel.result.x), hl.unpack(heel_strike.extra["x"])
    k = _warp(np.linspace(0, START_MID_INTERVALS, 601), new, old)
    u = np.empty((len(k), 14))
    a = k <= n0
    u[a] = basis(sl.n_ctrl, k[a] / n0)[0] @ sv["C"]
    u[~a] = basis(hl.n_ctrl, (k[~a] - n0) / STEP_INTERVALS)[0] @ hv["C"]
    u[np.ix_(~a, [0, 6, 10])] += shift
    k_f = np.concatenate([np.linspace(0, n0, sl.n_samples), n0 + np.linspace(0, STEP_INTERVALS, hl.n_samples)[1:]])
    F_old = np.concatenate([sv["F"], hv["F"][1:]])
    k_s = _warp(np.linspace(0, START_MID_INTERVALS, pb.layout.n_samples), new, old)
    F = np.stack([np.interp(k_s, k_f, F_old[:, j]) for j in range(12)], axis=1)
    T = START_MID_INTERVALS * heel_strike.result.duration / STEP_INTERVALS
    extra = np.asarray(start_heel.result.x[sl.slices()["extra"]])
    return pb.layout.pack(fit(u, pb.layout.n_ctrl, np.linspace(0, 1, len(k))), F, T=T, extra=extra)


def stop_mid_guess(pb: CompiledPhase, mid: PhaseOutcome, flat_stop: PhaseOutcome, step_length: float) -> np.ndarray:
    """A guess of 'stop_mid' on pb: the mid-stance step to the left's landing (s = HALF), the
    solved flat stop mirrored (from heel strike to the feet together) to the right's
    set-down, then held to the end; the braking step one step length."""
    n_land = HALF * STEP_INTERVALS
    n_down = STOP_MID_RIGHT[2][1]  # the right sets down
    ml, fl = mid.problem.layout, flat_stop.problem.layout
    mv, fv = ml.unpack(mid.extra["x"]), fl.unpack(flat_stop.result.x)
    k = np.linspace(0, STOP_MID_INTERVALS, 801)
    u = np.empty((len(k), 14))
    a = k <= n_land
    u[a] = basis(ml.n_ctrl, k[a] / STEP_INTERVALS)[0] @ mv["C"]
    s_stop = np.clip((k[~a] - n_land) / (n_down - n_land), 0.0, 1.0)
    u[~a] = (basis(fl.n_ctrl, s_stop)[0] @ fv["C"])[:, list(MIRROR_U)]
    u[np.ix_(~a, [0, 6, 10])] += step_length
    k_s = np.linspace(0, STOP_MID_INTERVALS, pb.layout.n_samples)
    s_mid = np.linspace(0, 1, ml.n_samples) * STEP_INTERVALS
    s_fl = n_land + np.linspace(0, 1, fl.n_samples) * (n_down - n_land)
    Fm = mirror_forces(np.asarray(fv["F"]))
    F = np.empty((len(k_s), 12))
    for j in range(12):
        F[:, j] = np.where(k_s <= n_land, np.interp(k_s, s_mid, mv["F"][:, j]), np.interp(k_s, s_fl, Fm[:, j]))
    h = mid.result.duration / STEP_INTERVALS
    T = n_land * h + flat_stop.result.duration + (STOP_MID_INTERVALS - n_down) * h
    return pb.layout.pack(fit(u, pb.layout.n_ctrl, k / STOP_MID_INTERVALS), F, T=T, extra=[0.0, 0.0, 0.0, 1.0])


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
    """The solvers a mid-stance delivery uses besides the lift's and the unload's: the
    heel-strike and mid-stance steps, the heel start (a cold guess), both mid transitions."""
    from deliversim.tasks.carry_midstance import mid_stance_problem

    carry = settings.carry()
    return [
        carry_problem(skel, carry.numerics, True, carry.rocker_end),
        mid_stance_problem(skel, carry.numerics),
        *(transition_problem(skel, transition_numerics(k), k) for k in ("start_heel", "start_mid", "stop_mid")),
    ]


def flat_settings(settings):
    """The same delivery with flat landings and heel-strike joins (its stop guesses ours)."""
    return replace(settings, landing="flat", join="heel_strike")

