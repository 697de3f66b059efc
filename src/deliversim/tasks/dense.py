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
from deliversim.tasks.coordinates import derivative_map

OUTPUT_RATE = 200.0  # Hz, trajectory.csv and every output built from the dense motion


def uniform_times(duration: float, rate: float = OUTPUT_RATE) -> np.ndarray:
    """(n,) times 0, 1/rate, ... up to and including duration (s): the last step may be shorter."""
    n = int(np.floor(duration * rate + 1e-9))
    t = np.arange(n + 1) / rate
    return t if abs(t[-1] - duration) < 1e-12 else np.append(t, duration)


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
    return Motion(skel, t, q, qd, qdd, tau, f, np.full(n, box_mass), np.array([name] * n), info={name: {}})


def max_root_residual(m: Motion) -> float:
    """Largest |root residual| force (N) over the rows of a motion (global_y, global_z)."""
    return float(np.max(np.abs(m.tau[:, :2])))
