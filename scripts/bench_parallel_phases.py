"""Benchmark: the default delivery's solve (from its seeds) with its independent phases one
after the other, in two threads (the fallback) and in two processes (the default).

    .venv/bin/python scripts/bench_parallel_phases.py [--repeat 2]

Builds once, warms up once, then prints the solve wall time (min and all of --repeat) of
each way and whether all give the same motion bit for bit. Why threads barely overlap
(IPOPT's MUMPS mutex): docs/findings/performance.md.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from deliversim.model.skeleton import load_skeleton
from deliversim.tasks import deliver, workers


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    skel, settings = load_skeleton(), deliver.DeliverySettings()
    deliver.prepare(skel, settings)
    fork = workers.can_fork
    ways = {"one after the other": ("1", fork), "two threads": ("2", lambda w: False), "two processes": ("2", fork)}
    print(f"deliversim parallel-phases benchmark: {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}")
    motions = {}
    for name, (n, can_fork) in ways.items():
        os.environ["DELIVERSIM_THREADS"] = n
        workers.can_fork = can_fork
        times = []
        for k in range(args.repeat + 1):
            t = time.perf_counter()
            out = deliver.solve_delivery(skel, settings)
            if k:
                times.append(time.perf_counter() - t)
        motions[name] = out.motion
        print(f"{name:<20} solve min {min(times):.2f} s  all {' '.join(f'{t:.2f}' for t in times)}")
    workers.can_fork = fork
    ref = next(iter(motions.values()))
    same = all(np.array_equal(m.q, ref.q) and np.array_equal(m.tau, ref.tau) for m in motions.values())
    print(f"the same motion bit for bit: {same}")


if __name__ == "__main__":
    main()
