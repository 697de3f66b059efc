"""Benchmark: solving the thesis baseline lift (80 N, 1.0 s, (0.5, 0.3) -> (0.2, 1.0) m).

    .venv/bin/python scripts/bench_lift.py [--runs 5] [--weight 80] [--duration 1.0]

Reported apart (wall seconds):
  - build, once per skeleton and numerics: the symbolic NLP (splines, planted-leg map,
    inverse dynamics at the samples, constraints) and IPOPT's nlpsol set-up (CasADi
    builds the derivative functions), then the posture and reach solvers' first calls;
  - solve, --runs times from the automatic initial guess (static postures at the box
    locations blended over time, weight spread over the feet), never from a previous
    solution: IPOPT's wall time (the DESIGN.md target, under 1 s on this 2-core machine)
    with its iteration count, and solve_lift's whole call (reach check, postures, guess,
    IPOPT, sampling the motion). Median over the runs, min and max in brackets.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import casadi

from deliversim.model.skeleton import load_skeleton
from deliversim.tasks.lift import lift_problem, solve_lift
from deliversim.tasks.posture import reach_posture
from deliversim.tasks.settings import LiftSettings, reach_gap

TARGET_S = 1.0  # DESIGN.md: a lifting solve in under 1 s


def _stats(xs: list[float]) -> str:
    return f"{statistics.median(xs):.3f} s [{min(xs):.3f} .. {max(xs):.3f}]"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="solves to time (default 5)")
    ap.add_argument("--weight", type=float, default=80.0, help="box weight (N)")
    ap.add_argument("--duration", type=float, default=1.0, help="lift duration (s)")
    args = ap.parse_args()

    # From the automatic guess: the warm-start seeds (deliversim.tasks.seeds) are off here.
    os.environ["DELIVERSIM_SEEDS"] = "0"
    settings = LiftSettings(weight=args.weight, duration=args.duration)
    print(
        f"deliversim lift benchmark: {settings.weight:g} N, {settings.duration:g} s, box ({settings.d1}, "
        f"{settings.h1}) -> ({settings.d2}, {settings.h2}) m; {args.runs} solves"
    )
    print(
        f"casadi {casadi.__version__} (IPOPT, MUMPS), python {platform.python_version()}, "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, load average "
        f"{os.getloadavg()[0]:.2f}"
    )

    skel = load_skeleton()
    t = time.perf_counter()
    pb = lift_problem(skel, settings.numerics, False)
    build = time.perf_counter() - t
    lay = pb.layout
    print(
        f"build        {build:.2f} s: symbolic NLP {build - pb.build_time:.2f} s + IPOPT set-up (nlpsol) "
        f"{pb.build_time:.2f} s; {lay.size} variables, {len(pb.lbg)} constraints"
    )
    t = time.perf_counter()
    reach_posture(skel, settings.d1, settings.h1, settings.weight / skel.gravity)
    t_posture = time.perf_counter() - t
    t = time.perf_counter()
    reach_gap(skel, settings.d1, settings.h1)
    t_reach = time.perf_counter() - t
    print(f"first calls  posture solver {t_posture:.2f} s, reach solver {t_reach:.2f} s (both cached after)")

    ipopt, whole, iters, status = [], [], [], set()
    for k in range(args.runs):
        t = time.perf_counter()
        out = solve_lift(skel, settings)
        whole.append(time.perf_counter() - t)
        r = out.result
        ipopt.append(r.wall_time)
        iters.append(r.iterations)
        status.add(r.status)
        print(
            f"  run {k + 1}: IPOPT {r.wall_time:.3f} s, {r.iterations} iterations, {r.status}, max violation "
            f"{r.max_violation:.1e}, objective {r.objective:.6g}; whole call {whole[-1]:.3f} s"
        )
    med = statistics.median(ipopt)
    print(
        f"solve (IPOPT)        median {_stats(ipopt)}, {statistics.median(iters):g} iterations "
        f"({min(iters)}..{max(iters)}), {statistics.median(ipopt) / statistics.median(iters) * 1e3:.1f} ms/iteration"
    )
    print(f"solve_lift (whole)   median {_stats(whole)}")
    verdict = "meets" if med < TARGET_S else "MISSES"
    print(f"target: IPOPT solve under {TARGET_S:g} s -> {verdict} it ({med:.3f} s); statuses {sorted(status)}")


if __name__ == "__main__":
    main()
