"""Benchmark: what a user waits for, end to end, running the real `deliversim` command.

    .venv/bin/python scripts/bench_end_to_end.py [--repeat 1] [--skip-cold]

Runs, each in a fresh process as a user would (wall time from start to exit):
  - the first run ever: the main job (`deliver --validate --rerun --video`) with an empty
    cache folder (DELIVERSIM_CACHE), so that it compiles the per-sample derivatives and the
    replay loop (deliversim.tasks.compiled);
  - `deliversim lift` (baseline lift), a warm-up run first;
  - `deliversim deliver` at the defaults;
  - `deliversim deliver --validate --rerun R --video V` (the README's main job);
  - `deliversim lift` with DELIVERSIM_SEEDS=0 (the solve from the automatic guess);
  - unless --skip-cold, `deliversim deliver` with DELIVERSIM_SEEDS=0 (about 10 minutes).
For each: wall, and from summary.json the build (CasADi/IPOPT set-up) and solve seconds;
the rest is imports, figures, report and files. The lift is set beside the bioptim anchor
of issue 17 (827 s for the same baseline lift, median of three, measured on this machine
by an earlier session). The sweep benchmark is scripts/bench_sweep.py.
Targets (issue 17): deliver <= 10 s, with validation, Rerun and video <= 20 s, lift <= 3 s,
the first run ever <= 90 s, a lift from the automatic guess < 1 s of solve, the cold
delivery <= 120 s of solve.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BIOPTIM_LIFT_S = 827.0  # s, issue 17: bioptim on the baseline lift, this machine
DELIVERSIM = [str(Path(sys.executable).with_name("deliversim"))]


def run(args: list[str], out: Path, env: dict | None = None) -> dict:
    t = time.perf_counter()
    p = subprocess.run(DELIVERSIM + args + ["--out", str(out)], capture_output=True, text=True,
                       env={**os.environ, **(env or {})}, timeout=3600)
    wall = time.perf_counter() - t
    if p.returncode not in (0, 1):  # 1: a validation check failed (the run folder is written)
        raise SystemExit(f"deliversim {' '.join(args)} failed ({p.returncode}): {p.stderr.strip()[-300:]}")
    s = json.loads((out / "summary.json").read_text())
    return {"wall": wall, "build": s.get("build_time_s", 0.0), "solve": s.get("solve_wall_time_s", s["solve_time_s"])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--skip-cold", action="store_true")
    a = ap.parse_args()
    print(f"deliversim end-to-end benchmark; {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}")
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        main_job = ["deliver", "--validate", "--rerun", str(d / "r.rrd"), "--video", str(d / "v.mp4")]
        first = [("first run ever (empty cache)", main_job, {"DELIVERSIM_CACHE": str(d / "empty-cache")})]
        cases = [("deliversim lift", ["lift"], None),
                 ("deliversim deliver", ["deliver"], None),
                 ("deliver --validate --rerun --video", main_job, None),
                 ("lift, no seeds", ["lift"], {"DELIVERSIM_SEEDS": "0"})]
        if not a.skip_cold:
            cases.append(("deliver, no seeds", ["deliver"], {"DELIVERSIM_SEEDS": "0"}))
        print(f"{'command':<38} {'wall s':>8} {'build s':>8} {'solve s':>8} {'rest s':>8}")
        for label, args, env in first:
            r = run(args, d / "first", env)
            rest = r["wall"] - r["build"] - r["solve"]
            print(f"{label:<38} {r['wall']:8.1f} {r['build']:8.1f} {r['solve']:8.2f} {rest:8.1f}")
        # The first run leaves its compilers running in the background: wait for them, so
        # that they do not share the cores with the runs timed next.
        while list((d / "empty-cache").rglob(".*.building")):
            time.sleep(0.5)
        run(["lift"], d / "warmup")
        for label, args, env in cases:
            rs = [run(args, d / f"{label.replace(' ', '_')}_{k}", env) for k in range(a.repeat)]
            w, b, s = (statistics.median(r[k] for r in rs) for k in ("wall", "build", "solve"))
            extra = f"   bioptim {BIOPTIM_LIFT_S:.0f} s = {BIOPTIM_LIFT_S / w:.0f}x this" if "lift" in label else ""
            print(f"{label:<38} {w:8.1f} {b:8.1f} {s:8.2f} {w - b - s:8.1f}{extra}")


if __name__ == "__main__":
    main()
