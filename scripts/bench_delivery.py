"""Whole-delivery solve time, all phases, against the motion's duration (build apart).

    .venv/bin/python scripts/bench_delivery.py [--cold]

Cases: the thesis defaults (80 N, 1.2 m/s, 2 steps), whose phases start from their own
stored seeds (deliversim.tasks.seeds), and 90 N at 1.1 m/s, which lies between the seeds
and is solved by warm starts from the nearest ones. --cold adds the defaults with the
seeds off (every phase from its automatic guess). Target (issue 4): solve time below the
duration of the motion.
"""

from __future__ import annotations

import argparse
import os
import time

from deliversim import load_skeleton
from deliversim.tasks import seeds
from deliversim.tasks.deliver import DeliverySettings, solve_delivery


def run(skel, label: str, settings: DeliverySettings) -> None:
    t = time.perf_counter()
    out = solve_delivery(skel, settings)
    wall = time.perf_counter() - t
    solve = sum(o.result.wall_time for o in out.phases.values())
    build = sum(o.build_time for o in out.phases.values())
    print(f"\n{label}")
    print(f"{'phase':<14}{'iter':>6}{'solve s':>9}{'T s':>7}  start")
    for name, o in out.phases.items():
        r = o.result
        print(f"{name:<14}{r.iterations:>6}{r.wall_time:>9.2f}{r.duration:>7.3f}  {r.start}")
    m = out.motion
    verdict = "met" if solve < m.duration else "MISSED"
    print(
        f"motion {m.duration:.2f} s; solve {solve:.2f} s = {solve / m.duration:.2f}x the motion (target {verdict}); "
        f"whole call {wall:.1f} s (the first one also builds the phases: {build:.1f} s)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cold", action="store_true", help="also solve the defaults with the seeds off")
    args = ap.parse_args()
    skel = load_skeleton()
    print(f"load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs")
    run(skel, "defaults (80 N, 1.2 m/s, 2 steps), seeded", DeliverySettings())
    run(skel, "90 N, 1.1 m/s, 2 steps, from the nearest seeds", DeliverySettings(weight=90.0, speed=1.1))
    if args.cold:
        os.environ[seeds.ENV_SWITCH] = "0"
        run(skel, "defaults, cold (seeds off)", DeliverySettings())


if __name__ == "__main__":
    main()
