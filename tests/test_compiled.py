"""The per-sample Functions compiled once and cached across runs (deliversim.tasks.compiled):
used on the second run without a rebuild, rebuilt when their key changes, safe when two
processes build at once, the same solution bit for bit cached, uncached and not compiled."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import casadi as ca
import pytest

from deliversim.tasks import compiled

# A fresh process (the compiled Functions are cached per process too): the baseline lift
# from the automatic guess; prints a hash of the solution's bits.
PROBE = """
import hashlib, os, time
os.environ["DELIVERSIM_SEEDS"] = "0"
from deliversim.model.body import BodySpec, skeleton_for
from deliversim.tasks.lift import lift_problem, solve_lift
from deliversim.tasks.settings import LiftSettings
stature = float(os.environ.get("PROBE_STATURE", "0"))
skel = skeleton_for(BodySpec(stature, 80.0, "male") if stature else BodySpec())
t = time.perf_counter()
lift_problem(skel, LiftSettings().numerics, False)
build = time.perf_counter() - t
o = solve_lift(skel, LiftSettings())
assert o.result.success
print("RESULT", hashlib.sha256(o.result.x.tobytes()).hexdigest(), o.result.iterations, f"{build:.3f}")
"""


def _run(cache: Path, **env) -> tuple[str, str]:
    """(solution hash, stderr) of PROBE run with cache as DELIVERSIM_CACHE."""
    e = {k: v for k, v in os.environ.items() if k != "DELIVERSIM_COMPILE"}
    e.update(DELIVERSIM_CACHE=str(cache), **env)
    p = subprocess.run([sys.executable, "-c", PROBE], env=e, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    line = next(ln for ln in p.stdout.splitlines() if ln.startswith("RESULT"))
    return line.split()[1], p.stderr


def _libraries(cache: Path) -> dict[str, float]:
    return {f.name: f.stat().st_mtime_ns for f in (cache / "functions").glob("*.so")}


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    cache = tmp_path_factory.mktemp("cache")
    bits, err = _run(cache)
    return cache, bits, err


def test_first_run_compiles_and_says_so(first_run):
    cache, _, err = first_run
    assert "compiling the per-sample derivatives" in err
    libs = _libraries(cache)
    # the lift's two per-sample Functions (samples, check points), each value, Jacobian, Hessian
    assert len(libs) == 6 and sum(n.startswith("sample_") for n in libs) == 3
    assert not [f for f in (cache / "functions").iterdir() if f.name.startswith(".")]  # no temporary left


def test_second_run_loads_without_rebuilding_and_gives_the_same_bits(first_run):
    cache, bits, _ = first_run
    before = _libraries(cache)
    again, err = _run(cache)
    assert "compiling" not in err
    assert _libraries(cache) == before  # nothing rewritten
    assert again == bits


def test_uncompiled_and_compilerless_runs_give_the_same_bits(first_run, tmp_path):
    _, bits, _ = first_run
    vm, err = _run(tmp_path / "off", DELIVERSIM_COMPILE="0")
    assert vm == bits and "compiling" not in err and not (tmp_path / "off" / "functions").exists()
    none, err = _run(tmp_path / "nocc", CC=str(tmp_path / "no-such-compiler"))
    assert none == bits
    assert err.count("are not compiled") == 1  # said once, not per Function


def test_another_body_gets_its_own_libraries(first_run):
    cache, bits, _ = first_run
    before = _libraries(cache)
    other, err = _run(cache, PROBE_STATURE="1.60")
    assert "compiling" in err and other != bits
    after = _libraries(cache)
    assert set(before) < set(after) and len(after) == 2 * len(before)


def test_a_changed_code_key_names_new_files(monkeypatch):
    fn = ca.Function("probe_fn_0123456789ab", [x := ca.SX.sym("x")], [x**2])
    path = compiled.library_path(fn)
    monkeypatch.setattr(compiled, "_code_key", lambda: b"another version")
    assert compiled.library_path(fn) != path


def test_two_processes_building_at_once(tmp_path):
    """Both start with an empty cache and compile the same files at the same time."""
    env = {**os.environ, "DELIVERSIM_CACHE": str(tmp_path)}
    env.pop("DELIVERSIM_COMPILE", None)
    pipe = subprocess.PIPE
    procs = [
        subprocess.Popen([sys.executable, "-c", PROBE], env=env, stdout=pipe, stderr=pipe, text=True) for _ in range(2)
    ]
    outs = [p.communicate(timeout=900) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [o[1][-1000:] for o in outs]
    hashes = {next(ln for ln in o[0].splitlines() if ln.startswith("RESULT")).split()[1] for o in outs}
    assert len(hashes) == 1
    assert len(_libraries(tmp_path)) == 6
    assert not [f for f in (tmp_path / "functions").iterdir() if f.name.startswith(".")]
    again, err = _run(tmp_path)
    assert "compiling" not in err and again in hashes


def test_cache_command_shows_and_clears(tmp_path):
    cache = tmp_path / "c"
    (cache / "functions").mkdir(parents=True)
    (cache / "functions" / "x.so").write_bytes(b"0" * 2000)
    env = {**os.environ, "DELIVERSIM_CACHE": str(cache)}
    cli = [str(Path(sys.executable).with_name("deliversim")), "cache"]
    shown = subprocess.run(cli, env=env, capture_output=True, text=True)
    assert shown.returncode == 0 and f"{cache}: 1 files" in shown.stdout and "functions/x.so" in shown.stdout
    cleared = subprocess.run([*cli, "clear"], env=env, capture_output=True, text=True)
    assert cleared.returncode == 0 and "(1 files)" in cleared.stdout and not cache.exists()
    bad = subprocess.run([*cli, "wipe"], env=env, capture_output=True, text=True)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
