"""Regenerate the warm-start seed library (src/deliversim/tasks/data/seeds/).

    .venv/bin/python scripts/make_seeds.py [--fresh | --polish]

Every seed comes from IPOPT on the current problems, each solve starting from the seeds
already stored (a blend or the nearest; old ones whose structure still fits included; --fresh deletes them
first, so the chain starts from the automatic guesses): the baseline lift and the 80 N,
1.2 m/s carrying step, the other thesis carrying cases by continuation from their
neighbours, then the deliveries of a grid (80-160 N by 20 N at 1.0-1.3 m/s by 0.1 m/s, 80 N
at 1.35 m/s, 80-120 N at 1.4 m/s), whose transitions, carrying step and unload become seeds too (and the
delivery's lift, which ends still, once per weight: lift_still; the thesis's lift at those
weights too). Prints each solve's start and iterations. Takes ~4 minutes from
the stored seeds, ~6 with --fresh (its first delivery's start transition from the guess:
~3 minutes; measured with DELIVERSIM_COMPILE=wait); run it after any change to a
problem's structure (tests/test_seeds.py says when). --polish only re-solves the stored
seeds that a re-solve still moves (a flat optimum) and stores where that ends. --resample
KIND, after a change of a phase's number of samples only: each stored seed of KIND (e.g.
transition_start) resampled to the current grid (the same splines, the forces
interpolated), solved there and stored. --heel only solves the heel-landing deliveries
(HEEL_DELIVERIES) and stores their transitions; --mid only the deliveries joined at
mid-stance (MID_DELIVERIES: the grid again) and stores their transitions, steps and unloads;
--human the same for the human model's deliveries (HUMAN_DELIVERIES, tasks.walking_model).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

from deliversim import load_skeleton
from deliversim.tasks import seeds
from deliversim.tasks.carry import CarrySettings, solve_carry
from deliversim.tasks.deliver import DeliverySettings, solve_delivery
from deliversim.tasks.lift import PhaseOutcome, SolveFailedError, solve_lift
from deliversim.tasks.seed_kinds import seed_problems
from deliversim.tasks.settings import UNLOAD_DEFAULTS, LiftSettings

# (case name, weight N, speed m/s); in order: each one starts from the nearest already made.
CARRY_CASES = [
    ("80N_1.2", 80.0, 1.2),
    ("160N_1.2", 160.0, 1.2),
    ("120N_1.2", 120.0, 1.2),
    ("80N_1.0", 80.0, 1.0),
    ("80N_1.3", 80.0, 1.3),
    ("80N_1.4", 80.0, 1.4),
]
# The deliveries: a grid over the box weight and the walking speed (plus 80 N at 1.35 m/s),
# so that an input inside it starts from the blend of the seeds around it
# (deliversim.tasks.seeds.blend). In order: each one starts from the seeds already made.
# At 1.4 m/s the two-step start has the hips and the elbow at their torque limits, and
# with the box kept below the carrying ceiling (tasks/transition.py) it converged for
# 80-120 N only: for 140 N IPOPT had not converged after 10 minutes of fallbacks.
GRID_WEIGHTS = (80.0, 100.0, 120.0, 140.0, 160.0)  # N
GRID_SPEEDS = (1.2, 1.1, 1.0, 1.3, 1.4)  # m/s (1.2 first: the thesis default)
BRISK_WEIGHTS = (80.0, 100.0, 120.0)  # N, at 1.4 m/s
THESIS = DeliverySettings.for_model("thesis")  # the grid's deliveries: the thesis model's (tasks.walking_model)
DELIVERIES = [(f"{w:g}N_{v:.1f}", replace(THESIS, weight=w, speed=v)) for v in GRID_SPEEDS[:4] for w in GRID_WEIGHTS]
DELIVERIES += [("80N_1.35", replace(THESIS, speed=1.35))]
DELIVERIES += [(f"{w:g}N_1.4", replace(THESIS, weight=w, speed=1.4)) for w in BRISK_WEIGHTS]
# Deliveries on heel landings (`deliver --landing heel`): only their transitions are stored
# (the heel-landing start and the stop from the flat foot; the step and the unload solve from
# the flat ones' seeds in seconds).
HEEL_DELIVERIES = [("80N_1.2", replace(THESIS, landing="heel"))]
# The deliveries joined at mid-stance (`deliver --landing heel --join mid_stance`), the same
# grid: their transitions, mid-stance step and unload (which starts on the stop's forces).
MID_DELIVERIES = [(case, replace(st, landing="heel", join="mid_stance")) for case, st in DELIVERIES]
# The human model's deliveries (`deliver --model human`, tasks.walking_model), the same grid:
# their mid-stance step and transitions (kinds *_human) and their unloads (lift_from_still,
# cases human_*).
HUMAN_DELIVERIES = [(case, DeliverySettings.for_model("human", weight=st.weight, speed=st.speed))
                    for case, st in DELIVERIES]


POLISH_ITERATIONS = 5  # a stored seed re-solves in at most this many iterations (tests/test_seeds.py: 10)
POLISH_MOVE = 1e-4  # ... and moves its control points by less than this (rad, m; the test: 1e-3)


def polish(pb, params: dict, r):
    """A point from which a re-solve takes at most POLISH_ITERATIONS, moves the control
    points by less than POLISH_MOVE and converges to IPOPT's tolerance (not its acceptable
    level): on a flat optimum (the 1.4 m/s step; a swinging toe's
    pitch) IPOPT stops at points from which a re-solve still takes 15 iterations or moves
    a toe by 1e-3 rad, so it is re-solved from where it stopped (at most 6 times)."""
    for _ in range(6):
        again = pb.solve(params, r.x, lam=(r.lam_x, r.lam_g), start=r.start, seeded=True)  # as a run starts
        if not again.success:
            break
        move = np.abs(pb.layout.unpack(again.x)["C"] - pb.layout.unpack(r.x)["C"]).max()
        if again.iterations <= POLISH_ITERATIONS and move < POLISH_MOVE and again.status == "Solve_Succeeded":
            break
        r = again
    return r


def polished(o: PhaseOutcome):
    return polish(o.problem, o.params, o.result)


def store(o: PhaseOutcome, case: str) -> None:
    r = polished(o)
    path = seeds.save(o.seed_kind, case, o.problem, o.params, r)
    first = o.result
    print(
        f"  {o.seed_kind:<18} {case:<10} {first.iterations:5d} it {first.wall_time:6.1f} s  from {first.start}"
        f"{' (polished)' if r is not first else ''} -> {path.name}"
    )


def repolish(skel) -> None:
    """Re-polish the stored seeds in place (the chain is not re-solved): each one whose
    re-solve takes more than POLISH_ITERATIONS or moves more than POLISH_MOVE."""
    for kind, build in _problems(skel).items():
        pb = build()
        for s in seeds.library(kind):
            params = pb.unpack_params(s.params)
            r = pb.solve(params, s.x, lam=(s.lam_x, s.lam_g), start=s.name, seeded=True)
            move = np.abs(pb.layout.unpack(r.x)["C"] - pb.layout.unpack(s.x)["C"]).max()
            if r.iterations > POLISH_ITERATIONS or move >= POLISH_MOVE:
                seeds.save(kind, s.name.split("__", 1)[1], pb, params, polish(pb, params, r))
                print(f"  {kind:<18} {s.name}: re-solve {r.iterations} it, moved {move:.1e} -> polished")


def _stored_layout(pb, x: np.ndarray):
    """The layout x was stored with: pb's with another number of samples (and check and
    balance points)."""
    from dataclasses import replace

    for balance in dict.fromkeys((pb.layout.balance_per_interval, 0)):
        for per in (pb.layout.checks_per_interval, 1, 2, 3, 4):
            for n in range(pb.layout.n_ctrl - 2, 20 * pb.layout.n_samples):
                lay = replace(pb.layout, n_samples=n, checks_per_interval=per, balance_per_interval=balance)
                if lay.size == x.size:
                    v = lay.unpack(x)
                    if np.allclose(lay.pack(v["C"], v["F"], v["T"], v["extra"]), x, atol=1e-6):
                        return lay
    raise ValueError(f"no layout of {x.size} entries with pb's splines")


def _problems(skel, numerics: dict | None = None) -> dict:
    """The seeded problems by kind, on their default numerics or with those fields replaced."""
    return seed_problems(skel, numerics)


def _carried_multipliers(old, pb, s) -> tuple[np.ndarray, np.ndarray] | None:
    """The seed's multipliers on pb, whose grid is the old problem's plus constraints of
    its own (the balance points): each constraint group and variable block pb shares with
    old keeps its multipliers, the new ones start at 0. None where the grids differ."""
    lay_o, lay_n = old.layout, pb.layout
    if s.lam_x.size != lay_o.size or s.lam_g.size != len(old.g_names):
        return None
    lam_x = np.zeros(lay_n.size)
    so, sn = lay_o.slices(), lay_n.slices()
    for k, sl in so.items():
        if sl.stop == sl.start:  # a block old does not have (its balance points)
            continue
        if sl.stop - sl.start != sn[k].stop - sn[k].start:
            return None
        lam_x[sn[k]] = s.lam_x[sl]
    names_o, names_n = np.array(old.g_names), np.array(pb.g_names)
    lam_g = np.zeros(len(names_n))
    for name in dict.fromkeys(old.g_names):
        io, i_n = np.flatnonzero(names_o == name), np.flatnonzero(names_n == name)
        if len(io) != len(i_n):
            return None
        lam_g[i_n] = s.lam_g[io]
    return lam_x, lam_g


def resample_seeds(skel, kind: str, part: tuple[int, int] = (1, 1)) -> None:
    """Re-solve every stored seed of kind on the current problem from its solution
    resampled to the current grid, and store it (polished); part (i, n): only every n-th
    seed from the i-th (n processes share the work). Where only balance points were added
    (the same samples) the solve starts from the seed's multipliers too. Seeds already on
    the current grid are left alone, so an interrupted run picks up where it stopped."""
    from types import SimpleNamespace

    from deliversim.tasks.refine import resample

    pb = _problems(skel)[kind]()
    without_balance = None
    i, n = part
    for s in seeds.library(kind)[i - 1::n]:
        if s.key == pb.structure_key:
            continue
        old = SimpleNamespace(layout=_stored_layout(pb, s.x))
        params = pb.unpack_params(s.params)
        lam = None
        if old.layout.n_samples == pb.layout.n_samples and old.layout.n_balance == 0 < pb.layout.n_balance:
            without_balance = without_balance or _problems(skel, {"balance_checks": 0})[kind]()
            lam = _carried_multipliers(without_balance, pb, s)
        x0 = resample(old, s.x, pb)
        r = pb.solve(params, x0, lam=lam, start=f"{s.name} resampled")
        if not r.success:
            # From the neighbours already on the current grid (a blend or the nearest), as
            # a delivery would start (140 N, 1.0 m/s's start transition: 1500 iterations
            # from its own resampled solution, 28 from its neighbour's).
            print(f"  {kind:<18} {s.name}: failed from its resampled solution ({r.status}, {r.iterations} it);"
                  " from the current seeds", flush=True)
            r = seeds.solve_from_seed_or_guess(kind, pb, params, lambda x0=x0: x0, exclude=(s.name,))
        if not r.success:
            print(f"  {kind:<18} {s.name}: FAILED ({r.status}, {r.iterations} it from {r.start})")
            continue
        r = polish(pb, params, r)
        seeds.save(kind, s.name.split("__", 1)[1], pb, params, r)
        print(f"  {kind:<18} {s.name}: {old.layout.n_samples} -> {pb.layout.n_samples} samples, {r.iterations} it, "
              f"{r.wall_time:.1f} s, objective {r.objective:.5f}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fresh", action="store_true", help="delete the stored seeds first")
    ap.add_argument("--polish", action="store_true", help="only re-polish the stored seeds in place")
    ap.add_argument("--resample", metavar="KIND", help="re-solve KIND's seeds resampled to the current grid")
    ap.add_argument("--deliveries", metavar="CASES",
                    help="only re-solve these deliveries of the grid (comma-separated, e.g. 80N_1.2) from the "
                         "stored seeds and store their phases (after --resample: the chain made consistent)")
    ap.add_argument("--heel", action="store_true", help="only the heel-landing deliveries (HEEL_DELIVERIES)")
    ap.add_argument("--mid", action="store_true", help="only the deliveries joined at mid-stance (MID_DELIVERIES)")
    ap.add_argument("--human", action="store_true", help="only the human model's deliveries (HUMAN_DELIVERIES)")
    ap.add_argument("--part", default="1/1", metavar="I/N",
                    help="with --resample: only every N-th seed from the I-th (to share the work among N processes)")
    args = ap.parse_args()
    i, _, n = args.part.partition("/")
    if not (i.isdigit() and n.isdigit() and 1 <= int(i) <= int(n)):
        ap.error(f"--part must be I/N with 1 <= I <= N, got {args.part!r}")
    skel = load_skeleton()
    if args.resample:
        resample_seeds(skel, args.resample, (int(i), int(n)))
        return
    if args.polish:
        repolish(skel)
        return
    if args.heel:
        solve_deliveries(skel, HEEL_DELIVERIES, ("transition_1", "transition_2"))
        return
    if args.mid:
        solve_deliveries(skel, MID_DELIVERIES)
        return
    if args.human:
        solve_deliveries(skel, HUMAN_DELIVERIES)
        return
    if args.deliveries:
        wanted = args.deliveries.split(",")
        unknown = sorted(set(wanted) - {case for case, _ in DELIVERIES})
        if unknown:
            ap.error(f"--deliveries: {', '.join(unknown)} not in the grid; allowed: "
                     f"{', '.join(case for case, _ in DELIVERIES)}")
        solve_deliveries(skel, [(c, st) for c, st in DELIVERIES if c in wanted])
        return
    if args.fresh:
        for old in seeds.SEED_DIR.glob("*.npz"):
            old.unlink()
    t0 = time.perf_counter()
    store(solve_lift(skel, LiftSettings()), "baseline")
    for w in GRID_WEIGHTS[1:]:  # `deliversim lift` and the sweeps at the grid's weights
        store(solve_lift(skel, LiftSettings(weight=w)), f"{w:g}N")
    # `deliversim unload` (the baseline reversed): from the lift's seed it took 683
    # iterations through the homotopy, cold 28 (docs/findings/seeds.md).
    store(solve_lift(skel, LiftSettings(**UNLOAD_DEFAULTS), phase="unload"), "unload")
    for case, weight, speed in CARRY_CASES:
        store(solve_carry(skel, CarrySettings.for_model("thesis", speed=speed, weight=weight)), case)
    solve_deliveries(skel, DELIVERIES)
    solve_deliveries(skel, HEEL_DELIVERIES, ("transition_1", "transition_2"))
    solve_deliveries(skel, MID_DELIVERIES)
    solve_deliveries(skel, HUMAN_DELIVERIES)
    print(f"done in {time.perf_counter() - t0:.0f} s")


def solve_deliveries(skel, deliveries, phases=("transition_1", "carry", "transition_2", "unload")) -> None:
    """Solve each (case, DeliverySettings) from the stored seeds and store these phases."""
    carried = {case for case, _, _ in CARRY_CASES}
    for case, settings in deliveries:
        try:
            out = solve_delivery(skel, settings)
        except SolveFailedError as e:  # reported, not stored; the grid has a hole there
            print(f"  delivery {case}: {e}")
            continue
        human = settings == DeliverySettings.for_model("human", weight=settings.weight, speed=settings.speed)
        for name in phases:
            if out.phases[name].seed_kind != "carry" or case not in carried:  # those are CARRY_CASES's
                # the human unloads beside the mid-stance ones (one kind: lift_from_still)
                store(out.phases[name], f"human_{case}" if human and name == "unload" else case)
        if settings.speed == GRID_SPEEDS[0] and "carry" in phases and settings.join == "heel_strike":
            store(out.phases["lift"], f"{settings.weight:g}N")  # the lift does not depend on the speed


if __name__ == "__main__":
    main()
