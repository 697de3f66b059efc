"""Cold starts of the walking phases on a coarse grid first (grid refinement).

The walking phases impose their constraints on six samples per knot interval (between
them the motion must stay balanced: docs/findings/smooth_walking.md). From a kinematic
guess IPOPT needs hundreds of iterations there; the same problem on two samples per knot
interval (the same splines, a third of the work per iteration) takes them at a third of
the cost, and its solution, resampled, starts the fine problem close to its optimum.

From a kinematic guess the dynamics are far from balanced (the guess's root residual is
several body weights), and IPOPT's path to balance wanders: the start transition's first
solve took 190 to 1270 iterations from inputs equal to 1e-10. ``through_balance`` solves it
with the root residual first allowed within ROOT_RESIDUAL_STEPS body weights, each step
from the last one's primal and dual point, then exactly: 100-150 iterations
(docs/findings/performance.md, "A guess within reach, balance by continuation...").
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from deliversim.tasks.problem import CompiledPhase, SolveResult, Start
from deliversim.tasks.settings import Numerics

COARSE_SAMPLES_PER_KNOT = 2
ROOT_RESIDUAL_STEPS = (0.3, 0.05)  # weights: the root residual's allowance, step by step, before 0


def through_balance(p: CompiledPhase, params: dict, x0: np.ndarray, ubg: np.ndarray | None = None,
                    steps=ROOT_RESIDUAL_STEPS) -> SolveResult:
    """Solve p from x0 with the root residual within +-r (in the weights its rows are
    scaled by) for r in steps, then 0, each solve warm-started from the last one's primal
    and dual point; ubg replaces the other rows' upper bounds, as for CompiledPhase.solve.
    Returns the last solve, with the iterations and wall time of all."""
    root = np.array(p.g_names) == "root_residual"
    lam, iterations, wall = None, 0, 0.0
    for r in (*steps, 0.0):
        lbg, upper = p.lbg.copy(), (p.ubg if ubg is None else ubg).copy()
        lbg[root], upper[root] = -r, r
        res = p.solve(params, x0, ubg=upper, lbg=lbg, lam=lam)
        iterations, wall = iterations + res.iterations, wall + res.wall_time
        x0, lam = res.x, (res.lam_x, res.lam_g)
    return replace(res, iterations=iterations, wall_time=wall)


def coarse_numerics(num: Numerics) -> Numerics:
    """The same numerics with two samples per knot interval (and three check points
    between), balanced at the samples only: a start for the fine grid, whose balance points
    bound the residual between its samples (on this coarse grid they would bind a motion
    that the fine one does not have to make)."""
    n = COARSE_SAMPLES_PER_KNOT * (num.n_ctrl - 3) + 1
    return replace(num, n_samples=n, checks_per_interval=3, balance_checks=0)


def resample(coarse: CompiledPhase, x: np.ndarray, fine: CompiledPhase) -> np.ndarray:
    """A fine-grid decision vector from a coarse-grid one: the same control points,
    duration and extras, the contact forces interpolated linearly at the fine samples."""
    v = coarse.layout.unpack(x)
    s_c = np.linspace(0.0, 1.0, coarse.layout.n_samples)
    s_f = np.linspace(0.0, 1.0, fine.layout.n_samples)
    F = np.stack([np.interp(s_f, s_c, v["F"][:, k]) for k in range(v["F"].shape[1])], axis=1)
    return np.clip(fine.layout.pack(v["C"], F, v["T"], v["extra"]), fine.lbx, fine.ubx)


def coarse_first(fine: CompiledPhase, build_coarse, params: dict, guess_for, record: list, near: bool = True):
    """A guess() for solve_from_seed_or_guess on the fine problem: guess_for(coarse) (x0,
    or (x0, (lam_x, lam_g))) solved on the coarse problem build_coarse() returns (built
    only then: a seeded solve never needs it), resampled (a problem.Start, near an optimum
    if near and the coarse solve converged); the coarse SolveResult is appended to record
    (for with_first_solve). Where the fine problem is no finer,
    guess_for(fine) itself."""

    def guess() -> np.ndarray:
        coarse = build_coarse()
        if coarse.layout.n_samples >= fine.layout.n_samples:
            return guess_for(fine)
        g = guess_for(coarse)
        x0, lam = g if isinstance(g, tuple) else (g, None)
        r: SolveResult = coarse.solve(params, x0, lam=lam)
        if not r.success and r.max_violation <= 1e-6:
            r = coarse.solve(params, r.x, lam=(r.lam_x, r.lam_g))
        record.append(r)
        if not r.success:
            return resample(coarse, x0, fine)
        return Start(resample(coarse, r.x, fine), near=near)  # near: a small barrier, it is close

    return guess
