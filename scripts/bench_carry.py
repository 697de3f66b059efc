"""Carrying step solve time (build reported apart), three ways:

    .venv/bin/python scripts/bench_carry.py [--runs 3]

  cold       from the automatic kinematic guess (seeds off)
  neighbour  warm start from the nearest seed other than the case's own (a real
             continuation: what a request between the stored cases costs)
  own seed   from the case's own stored seed (IPOPT re-verifies a converged point)
for the thesis cases 80 N at 1.0 / 1.2 / 1.4 m/s and 160 N at 1.2 m/s (cold for 80 N at
1.2 m/s only: 1.4 m/s has no solution from the kinematic guess).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from deliversim import load_skeleton
from deliversim.tasks import seeds
from deliversim.tasks.carry import CarrySettings, carry_problem, solve_carry

CASES = [(80.0, 1.2), (160.0, 1.2), (80.0, 1.0), (80.0, 1.4)]


def _run(skel, settings, runs, exclude=()):
    times, iters, start = [], [], ""
    for _ in range(runs):
        o = solve_carry(skel, settings, exclude_seeds=exclude)
        times.append(o.result.wall_time)
        iters.append(o.result.iterations)
        start = o.result.start
    return statistics.median(times), iters[0], start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    skel = load_skeleton()
    t = time.perf_counter()
    carry_problem(skel, CarrySettings.for_model("thesis").numerics)
    print(f"build: {time.perf_counter() - t:.2f} s; load average {os.getloadavg()[0]:.2f}")
    print(f"{'case':<14}{'how':<11}{'iter':>6}{'solve s':>9}{'x step':>8}  start")
    for weight, speed in CASES:
        s = CarrySettings.for_model("thesis", speed=speed, weight=weight)
        own = f"carry__{weight:g}N_{speed:.1f}"
        rows = [("neighbour", (own,)), ("own seed", ())]
        if (weight, speed) == (80.0, 1.2):
            rows.insert(0, ("cold", None))
        for how, exclude in rows:
            if exclude is None:
                os.environ[seeds.ENV_SWITCH] = "0"
                med, it, start = _run(skel, s, 1)
                del os.environ[seeds.ENV_SWITCH]
            else:
                med, it, start = _run(skel, s, args.runs, exclude)
            case = f"{weight:g} N {speed:g} m/s"
            print(f"{case:<14}{how:<11}{it:>6}{med:>9.2f}{med / s.duration:>8.2f}  {start}")
    print("x step: solve time over the step's duration")


if __name__ == "__main__":
    main()
