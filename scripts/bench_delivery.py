"""Whole-delivery solve time, all phases, against the motion's duration (build apart).

    .venv/bin/python scripts/bench_delivery.py [--cold] [--model human|thesis] [--join mid_stance]

Cases: the thesis's inputs (80 N, 1.2 m/s, 2 steps) on the walking model (default human;
tasks.walking_model), whose phases start from their own
stored seeds (deliversim.tasks.seeds), and OFF_GRID, inputs between the seeds of the grid
(80-160 N by 20 N, 1.0-1.4 m/s by 0.1 m/s: scripts/make_seeds.py), solved from blends of
the seeds around them. --cold adds the defaults with the seeds off (every phase from its
automatic guess). --model thesis --join mid_stance: the same cases for the thesis's delivery
joined at mid-stance (heel landings, every join C2; seeds: scripts/make_seeds.py --mid); the
human model's seeds: scripts/make_seeds.py --human.
Target (issue 4): solve time below the duration of the motion. The solve
time is the wall clock of solve_delivery with its phases built, independent phases
solving two at a time (deliversim.tasks.threads; DELIVERSIM_THREADS=1 for one at a time).
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace

from deliversim import load_skeleton
from deliversim.tasks import seeds
from deliversim.tasks.deliver import DeliverySettings, prepare, solve_delivery
from deliversim.tasks.threads import n_threads
from deliversim.tasks.walking_model import DEFAULT_MODEL, MODELS

# (weight N, speed m/s) between the grid's seeds on both axes, and one on a grid line
OFF_GRID = [(90.0, 1.15), (130.0, 1.05), (150.0, 1.25), (110.0, 1.2), (120.0, 1.35)]


def run(skel, label: str, settings: DeliverySettings) -> float:
    """Solve and print one delivery; returns solve time / motion duration.

    The solve time is the wall-clock time of solve_delivery once its phases are built
    (prepare), with independent phases solving at the same time (deliversim.tasks.threads);
    the sum of the phases' own solve times is printed next to it."""
    t = time.perf_counter()
    prepare(skel, settings)
    build_wall = time.perf_counter() - t
    t = time.perf_counter()
    out = solve_delivery(skel, settings)
    solve = time.perf_counter() - t
    phase_sum = sum(o.result.wall_time for o in out.phases.values())
    print(f"\n{label}")
    print(f"{'phase':<14}{'iter':>6}{'solve s':>9}{'T s':>7}  start")
    for name, o in out.phases.items():
        r = o.result
        print(f"{name:<14}{r.iterations:>6}{r.wall_time:>9.2f}{r.duration:>7.3f}  {r.start}")
    m = out.motion
    verdict = "met" if solve < m.duration else "MISSED"
    print(
        f"motion {m.duration:.2f} s; solve {solve:.2f} s = {solve / m.duration:.2f}x the motion (target {verdict}; "
        f"{n_threads()} threads, phases' own solve times {phase_sum:.2f} s); building {build_wall:.1f} s"
    )
    return solve / m.duration


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cold", action="store_true", help="also solve the defaults with the seeds off")
    ap.add_argument("--model", choices=MODELS, default=DEFAULT_MODEL, help="the walking model (default human)")
    ap.add_argument("--join", choices=("heel_strike", "mid_stance"), default=None,
                    help="with --model thesis, mid_stance: its delivery joined at mid-stance (with heel landings)")
    args = ap.parse_args()
    skel = load_skeleton()
    mid = {"landing": "heel", "join": "mid_stance"} if args.join == "mid_stance" else {}
    base = DeliverySettings.for_model(args.model, **mid)
    print(f"load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs; model {args.model}, join {base.join}")
    run(skel, "defaults (80 N, 1.2 m/s, 2 steps), seeded", base)
    ratios = [
        run(skel, f"{w:g} N, {v:g} m/s, 2 steps, between the seeds", replace(base, weight=w, speed=v))
        for w, v in OFF_GRID
    ]
    met = sum(r < 1 for r in ratios)
    span = f"{min(ratios):.2f}x to {max(ratios):.2f}x"
    print(f"\nbetween the seeds: solve / motion {span}; target met in {met} of {len(ratios)}")
    if args.cold:
        os.environ[seeds.ENV_SWITCH] = "0"
        run(skel, "defaults, cold (seeds off)", base)


if __name__ == "__main__":
    main()
