"""Warm starts from a library of converged phases (primal and dual), shipped with the package.

Every phase solve first starts IPOPT from stored seeds of the same problem structure: a
convex blend of the BLEND_SEEDS nearest (distance between packed parameters, scaled by
PARAM_SCALES), else the nearest, else a homotopy from it, else (none of this structure) the
nearest seed of another structure with the same variables, else the automatic guess. The
answer is always IPOPT's, on the current problem, with the same convergence and violation
checks; a seed only decides where IPOPT starts (``SolveResult.start`` says which, and the
run's summary.json records it).

Seeds are made by ``scripts/make_seeds.py`` and stored as ``data/seeds/<phase>__<case>.npz``:
x, lam_x, lam_g, the packed parameters and the structure key of the problem. A seed whose
key differs from the current problem's is ignored (tests/test_seeds.py fails until they are
regenerated). Why blends, and why convex: docs/findings/seeds.md.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, replace
from functools import cache
from importlib.resources import files
from pathlib import Path

import numpy as np

from deliversim.tasks.problem import CompiledPhase, SolveResult, Start

SEED_DIR = Path(str(files("deliversim.tasks") / "data" / "seeds"))
PARAM_SCALES = {"box_mass": 4.0, "duration": 0.1, "step_length": 0.05}  # kg, s, m
# Kinds whose boundary states' time derivatives count in larger units: at unit scale the
# human start's end-state accelerations swamped the positions and the blend mixed seeds of
# other box weights (docs/findings/seeds.md, "Blending the human start").
# The human stop's start state likewise (unscaled, its nearest seed could be one of another
# box weight: docs/findings/seeds.md, "The stop's nearest seed").
KIND_SCALES = {"transition_start_mid_human": {"du0": 10.0, "du1": 10.0, "ddu1": 100.0},
               "transition_start_mid3_human": {"du0": 10.0, "du1": 10.0, "ddu1": 100.0},
               "transition_stop_mid_human": {"du0": 10.0, "ddu0": 100.0}}
# DELIVERSIM_SEEDS=0 turns the library off (every solve starts from the automatic guess).
ENV_SWITCH = "DELIVERSIM_SEEDS"
BLEND_SEEDS = 6  # a blended start combines at most this many nearest seeds
# Kinds that start from the nearest seed, not a blend. None now: with its regenerated seeds the
# human stop converges faster from its blends (docs/findings/seeds.md, "The human model's stop").
NEAREST_ONLY: tuple[str, ...] = ()
HOMOTOPY_STEPS = 4  # warm-started solves from a seed's parameters to the requested ones
NEXT_SEEDS = 2  # where the nearest seed fails, the next this many nearest are tried before the homotopy
FEASIBLE = 1e-6  # a failed solve this close to feasible is restarted once from where it stopped


@dataclass(frozen=True)
class Seed:
    name: str
    key: str
    params: np.ndarray  # packed parameters of the stored solve
    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray


def seeds_enabled() -> bool:
    return os.environ.get(ENV_SWITCH, "1") != "0"


@cache
def _load(path: Path) -> Seed:
    with np.load(path) as z:
        return Seed(path.stem, str(z["key"]), z["params"], z["x"], z["lam_x"], z["lam_g"])


def library(phase: str, directory: Path = SEED_DIR) -> list[Seed]:
    """All stored seeds of a phase ('lift', 'unload', 'carry', 'transition_start', ...)."""
    return [_load(p) for p in sorted(directory.glob(f"{phase}__*.npz"))]


def _scales(pb: CompiledPhase, phase: str = "") -> np.ndarray:
    """(n_params,) the units each packed parameter counts in the seeds' distance."""
    scales = PARAM_SCALES | KIND_SCALES.get(phase, {})
    return np.concatenate([np.full(pb.param_sizes[n], scales.get(n, 1.0)) for n in pb.param_names])


def nearest(phase: str, pb: CompiledPhase, params: dict, exclude: tuple[str, ...] = ()) -> Seed | None:
    """The stored seed of this phase and structure nearest to params, or None."""
    found = _candidates(phase, pb, params, exclude)
    return found[0] if found else None


def _candidates(phase: str, pb: CompiledPhase, params: dict, exclude: tuple[str, ...]) -> list[Seed]:
    """Seeds of this phase and structure, nearest first ([] with the library switched off)."""
    if not seeds_enabled():
        return []
    p, sc = pb.pack_params(params), _scales(pb, phase)
    key = pb.structure_key
    found = [s for s in library(phase) if s.key == key and s.name not in exclude and s.params.shape == p.shape]
    return sorted(found, key=lambda s: float(np.linalg.norm((s.params - p) / sc)))


def other_structure(phase: str, pb: CompiledPhase, params: dict, exclude: tuple[str, ...] = ()) -> Seed | None:
    """The seed nearest to params among this phase's seeds of another structure whose
    variables are laid out as pb's (a schedule or a bound changed: a toe roll, a roll-down),
    or None. Only its x can serve (its multipliers belong to other constraints): a start near
    an optimum, much nearer than the automatic guess."""
    if not seeds_enabled():
        return None
    p, sc = pb.pack_params(params), _scales(pb, phase)
    size, key = pb.layout.size, pb.structure_key
    found = [s for s in library(phase) if s.key != key and s.name not in exclude
             and s.params.shape == p.shape and s.x.shape == (size,)]
    return min(found, key=lambda s: float(np.linalg.norm((s.params - p) / sc)), default=None)


# Spline coordinates that are lengths (m): the pelvis point's and the balls' positions.
LENGTH_COORDS = ("global_y", "global_z", "ball_y_r", "ball_z_r", "ball_y_l", "ball_z_l")


def similar_start(pb: CompiledPhase, x: np.ndarray) -> np.ndarray:
    """x, a solution for the thesis's body, made geometrically similar for pb's body: the
    length coordinates (and their rates, at the samples and check points) and a walking
    phase's box offsets (d, h) times pb.length_scale; angles, durations and the forces
    (scaled by the weight already) as they are. x itself for the thesis's body.
    Measured: docs/findings/bodies.md."""
    k = pb.length_scale
    if k == 1.0:
        return x
    lay = pb.layout
    v = lay.unpack(np.array(x, dtype=float))
    cols = [j for j, n in enumerate(pb.coords.names) if n in LENGTH_COORDS]
    n = lay.n_ind
    v["C"][:, cols] *= k
    v["U"][:, [b * n + j for b in range(3) for j in cols]] *= k
    v["M"][:, cols] *= k
    extra = np.array(v["extra"], dtype=float)
    if "ball_y_r" in pb.coords.names and len(extra) >= 2:
        extra[:2] *= k  # the box's offset from the pelvis point (carry.hold_box)
    sl = lay.slices()
    out = np.array(x, dtype=float)
    for key in ("C", "U", "M"):
        out[sl[key]] = v[key].ravel(order="F")
    out[sl["extra"]] = extra
    return out


def blend(phase: str, pb: CompiledPhase, params: dict, exclude: tuple[str, ...] = ()) -> Seed | None:
    """The convex combination of the BLEND_SEEDS nearest seeds whose parameters are nearest
    to params (scaled as in nearest), as a Seed named after its parts and weights; None when
    fewer than two seeds fit or one of them takes (nearly) all the weight (then the nearest
    seed is that start already)."""
    near = _candidates(phase, pb, params, exclude)[:BLEND_SEEDS]
    if len(near) < 2:
        return None
    p, sc = pb.pack_params(params), _scales(pb, phase)
    D = np.stack([(s.params - p) / sc for s in near], axis=1)  # (n_params, k)
    if not np.any(D[:, 0]):  # the nearest seed is these very inputs: it takes all the weight
        return None
    from scipy.optimize import nnls  # here: 0.6 s to import, and a run at a seed needs no blend

    # min |D w| over w >= 0 with sum(w) = 1: the sum as a heavily weighted extra row
    rho = 1e3 * max(1.0, float(np.abs(D).max()))
    w, _ = nnls(np.vstack([D, np.full((1, len(near)), rho)]), np.r_[np.zeros(len(p)), rho])
    w = w / w.sum()
    if w.max() > 0.99:
        return None
    used = [(wi, s) for wi, s in zip(w, near, strict=True) if wi > 1e-3]
    total = sum(wi for wi, _ in used)

    def mix(attr: str) -> np.ndarray:
        return sum(wi / total * getattr(s, attr) for wi, s in used)

    name = " + ".join(f"{wi / total:.2f} {s.name}" for wi, s in used)
    return Seed(name, near[0].key, mix("params"), mix("x"), mix("lam_x"), mix("lam_g"))


def solve_from_seed_or_guess(
    phase: str, pb: CompiledPhase, params: dict, guess, exclude: tuple[str, ...] = (), **kw
) -> SolveResult:
    """Warm start from the blend of the nearest seeds (if there is one), else or if that
    fails from the nearest seed, then from the NEXT_SEEDS next nearest (each seeded start
    at most problem.SEEDED_MAX_ITER iterations); if they fail, walk from the nearest seed's
    parameters to these in HOMOTOPY_STEPS warm-started solves; with no seed of this structure, from the
    nearest seed of another one (other_structure; primal only, as near an optimum); if
    there is no seed or all fail, solve from
    guess() (a callable returning x0, (x0, (lam_x, lam_g)) to start from multipliers
    too, or a problem.Start), restarting once from where that solve stopped if it stopped feasible but
    unconfirmed. kw go to CompiledPhase.solve. The result's
    iterations and wall_time count every attempt; its start says which path gave it."""
    seed = nearest(phase, pb, params, exclude)
    # For another body the thesis body's seeds are made similar to it, and the start says so.
    similar = "" if pb.length_scale == 1.0 else f" (made similar: lengths x {pb.length_scale:.3f})"
    if seed is not None:
        seed = replace(seed, x=similar_start(pb, seed.x))
    spent = [0, 0.0]

    def attempt(values: dict, x0, lam=None, start="guess", near=False) -> SolveResult:
        seeded = start.startswith(("seed ", "blend of seeds"))  # a seed, a blend, a homotopy step from a seed
        r = pb.solve(values, x0, lam=lam, start=start, near=near, seeded=seeded, **kw)
        spent[0] += r.iterations
        spent[1] += r.wall_time
        return r

    blend_failed = []

    def total(r: SolveResult) -> SolveResult:
        start = f"{r.start} (after a failed blend)" if blend_failed else r.start
        return replace(r, iterations=spent[0], wall_time=spent[1], start=start)

    mixed = blend(phase, pb, params, exclude) if seed is not None and phase not in NEAREST_ONLY else None
    if mixed is not None:
        mixed = replace(mixed, x=similar_start(pb, mixed.x))
        r = attempt(params, mixed.x, (mixed.lam_x, mixed.lam_g), f"blend of seeds {mixed.name}{similar}")
        if r.success:
            return total(r)
        blend_failed.append(mixed.name)
    if seed is not None:
        name = f"seed {seed.name}{similar}"
        r = attempt(params, seed.x, (seed.lam_x, seed.lam_g), name)
        if r.success:
            return total(r)
        for other in _candidates(phase, pb, params, exclude)[1 : 1 + NEXT_SEEDS]:
            nxt = f"seed {other.name}{similar} (the nearest failed)"
            r = attempt(params, similar_start(pb, other.x), (other.lam_x, other.lam_g), nxt)
            if r.success:
                return total(r)
        p_seed, p_goal = seed.params, pb.pack_params(params)
        x, lam = seed.x, (seed.lam_x, seed.lam_g)
        for k in range(1, HOMOTOPY_STEPS + 1):
            r = attempt(pb.unpack_params(p_seed + k / HOMOTOPY_STEPS * (p_goal - p_seed)), x, lam, name)
            if not r.success:
                break
            x, lam = r.x, (r.lam_x, r.lam_g)
        if r.success:
            return total(replace(r, start=f"{name}, {HOMOTOPY_STEPS} homotopy steps"))
    if seed is None and (other := other_structure(phase, pb, params, exclude)) is not None:
        r = attempt(params, similar_start(pb, other.x), near=True,
                    start=f"seed {other.name} of another structure (primal only){similar}")
        if r.success:
            return total(r)
    g = guess()
    if not isinstance(g, Start):
        g = Start(*g) if isinstance(g, tuple) else Start(g)
    r = attempt(params, g.x, g.lam, near=g.near)
    start = "guess" if seed is None else "guess (the seed failed)"
    if not r.success and r.max_violation <= FEASIBLE:
        # IPOPT stopped at a feasible point without confirming it (numerical trouble in the
        # step computation, say): one restart from there, with its multipliers.
        r = attempt(params, r.x, (r.lam_x, r.lam_g), start)
        start += ", restarted once"
    return total(replace(r, start=start))


def with_first_solve(r: SolveResult, first: list[SolveResult], what: str) -> SolveResult:
    """r counting the first solves of the automatic guess (with `what` held, capped or
    relaxed; then on the coarse grid) in its iterations and time, and its start label
    saying so: whether the last of them converged, and their iterations."""
    outcome = "solved" if first[-1].success else "failed"
    its, wall = sum(f.iterations for f in first), sum(f.wall_time for f in first)
    return replace(
        r,
        iterations=r.iterations + its,
        wall_time=r.wall_time + wall,
        start=f"{r.start} (first {outcome} with {what}, {its} it)",
    )


def save(phase: str, case: str, pb: CompiledPhase, params: dict, r: SolveResult, directory: Path = SEED_DIR) -> Path:
    """Store a converged solve as seed <phase>__<case>.npz (atomically)."""
    if not r.success:
        raise ValueError(f"refusing to store the failed solve of {phase} {case} as a seed")
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{phase}__{case}.npz"
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(
        tmp,
        key=pb.structure_key,
        params=pb.pack_params(params),
        x=r.x,
        lam_x=r.lam_x,
        lam_g=r.lam_g,
        info=json.dumps({"iterations": r.iterations, "objective": r.objective, "start": r.start}),
    )
    tmp.replace(path)
    _load.cache_clear()
    return path
