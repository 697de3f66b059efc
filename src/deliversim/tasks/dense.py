"""A solved phase evaluated on any time grid, from the solution itself.

The joint profiles are the solution's B-splines (q, qd, qdd through the phase's coordinate
map), the contact forces its force interpolant (linear between the optimisation samples:
the same piecewise-linear functions whose rate the objective penalises), and the torques
the inverse dynamics of each row with that row's forces. At the samples this is the
optimisation's own motion; between them the root residual (tau[:, :3]) shows how well the
motion is balanced there (summary.json: max_root_residual_N).
"""

from __future__ import annotations

import numpy as np

from deliversim.dynamics.functions import N_CONTACT, dynamics_functions
from deliversim.motion.bspline import basis
from deliversim.motion.motion import Motion
from deliversim.motion.shift import shift_motion
from deliversim.tasks.coordinates import derivative_map

OUTPUT_RATE = 200.0  # Hz, trajectory.csv and every output built from the dense motion


def uniform_times(duration: float, rate: float = OUTPUT_RATE) -> np.ndarray:
    """(n,) times 0, 1/rate, ... up to and including duration (s): the last step may be shorter."""
    n = int(np.floor(duration * rate + 1e-9))
    t = np.arange(n + 1) / rate
    return t if abs(t[-1] - duration) < 1e-9 else np.append(t, duration)


def part_duration(part: tuple) -> float:
    """How long (s) a part of dense_sequence plays: its phase's duration, times its `until`."""
    return part[0].result.duration * (part[4] if len(part) > 4 else 1.0)


def dense_sequence(parts: list[tuple], rate: float = OUTPUT_RATE) -> Motion:
    """Solved phases played one after the other on one uniform grid of `rate` Hz from t = 0
    (its last row at the end). parts: (PhaseOutcome, y shift (m), mirrored, phase name) or
    (..., until): the phase played from its start to the fraction `until` of its duration
    (a carrying step cut where the stop transition starts)."""
    starts = np.concatenate([[0.0], np.cumsum([part_duration(p) for p in parts])])
    t = uniform_times(starts[-1], rate)
    which = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(parts) - 1)
    pieces = []
    for k, (o, dy, mirror, name, *_) in enumerate(parts):
        local = t[which == k] - starts[k]
        if len(local):
            pieces.append(shift_motion(evaluate_phase(o, local, name), dy, mirror, name, starts[k]))
    keys = ("time", "q", "qd", "qdd", "tau", "f_contact", "box_mass", "phase")
    cols = {k: np.concatenate([getattr(m, k) for m in pieces]) for k in keys}
    return Motion(pieces[0].skeleton, **cols, info={k: v for m in pieces for k, v in m.info.items()})


def evaluate_phase(outcome, t: np.ndarray, phase: str | None = None) -> Motion:
    """Motion of a solved PhaseOutcome at phase times t (n,) in [0, duration] (s)."""
    pb, r, params = outcome.problem, outcome.result, outcome.params
    skel = outcome.motion.skeleton
    lay = pb.layout
    C = lay.unpack(r.x)["C"]
    T = r.duration
    t = np.clip(np.asarray(t, dtype=float), 0.0, T)
    n = len(t)
    N0, N1, N2 = basis(lay.n_ctrl, t / T)
    u, ud, udd = N0 @ C, N1 @ C / T, N2 @ C / T**2
    ankle_y = np.asarray(params["ankle_y"], dtype=float)
    q, qd, qdd, _ = (np.asarray(a).T for a in derivative_map(pb.coords).map(n)(u.T, ud.T, udd.T, ankle_y))
    s_samples = np.linspace(0.0, T, lay.n_samples)
    f = np.stack([np.interp(t, s_samples, r.f_contact[:, k]) for k in range(2 * N_CONTACT)], axis=1)
    box_mass = float(params["box_mass"])
    tau_fn = dynamics_functions(skel).inverse_dynamics.map(n)
    tau = np.asarray(tau_fn(q.T, qd.T, qdd.T, box_mass, f.T, np.zeros((N_CONTACT, n)))).T
    name = phase or str(outcome.motion.phase[0])
    info = {name: {"passive": dict(pb.passive)} if any(pb.passive.values()) else {}}
    return Motion(skel, t, q, qd, qdd, tau, f, np.full(n, box_mass), np.array([name] * n), info=info)


def max_root_residual(m: Motion) -> float:
    """Largest |root residual| force (N) over the rows of a motion (global_y, global_z)."""
    return float(np.max(np.abs(m.tau[:, :2])))


def residual_report(m: Motion) -> dict:
    """For summary.json: the output rate (Hz) and the largest root residual force (N) and
    moment (N m) over all rows and per phase."""
    per = {p: float(np.max(np.abs(m.tau[m.phase == p, :2]))) for p in m.phases}
    return {
        "output_rate_Hz": float(round(1.0 / np.median(np.diff(m.time)), 6)) if len(m.time) > 1 else None,
        "max_root_residual_N": max_root_residual(m),
        "max_root_residual_moment_Nm": float(np.max(np.abs(m.tau[:, 2]))),
        "max_root_residual_N_per_phase": per,
    }
