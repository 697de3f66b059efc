"""The per-sample Functions compiled once and cached across runs (deliversim.tasks.compiled),
and the cheap expressions' derivatives stored beside them (deliversim.tasks.stored): built
on first use, used on the second run without a rebuild, rebuilt when their key changes,
safe when two processes build at once, and the same solution bit for bit compiled, cached,
stored, waited for and not compiled."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import casadi as ca
import pytest

from deliversim.tasks import compiled, stored

# A fresh process (the compiled Functions are cached per process too): the baseline lift
# from the automatic guess; prints a hash of the solution's bits and whether the per-sample
# Functions ran compiled ("External") or in CasADi's virtual machine ("SXFunction").
PROBE = """
import hashlib, os
os.environ["DELIVERSIM_SEEDS"] = "0"
from deliversim.model.body import BodySpec, skeleton_for
from deliversim.tasks.lift import lift_problem, solve_lift
from deliversim.tasks.settings import LiftSettings
stature = float(os.environ.get("PROBE_STATURE", "0"))
skel = skeleton_for(BodySpec(stature, 80.0, "male") if stature else BodySpec())
o = solve_lift(skel, LiftSettings())
assert o.result.success
pb = lift_problem(skel, LiftSettings().numerics, False)
kind = pb.assembled.blocks[0].functions.hess_nz.class_name()
from deliversim.tasks import stored
print("RESULT", hashlib.sha256(o.result.x.tobytes()).hexdigest(), kind, stored.reads)
"""
N_LIBRARIES = 6  # the lift's two per-sample Functions (samples, check points): value, Jacobian, Hessian


def _env(cache: Path, **env) -> dict:
    e = {k: v for k, v in os.environ.items() if k != "DELIVERSIM_COMPILE"}
    e.update(DELIVERSIM_CACHE=str(cache), **env)
    return e


def _result(stdout: str) -> tuple[str, str]:
    """(solution hash, Function class) of PROBE."""
    line = next(ln for ln in stdout.splitlines() if ln.startswith("RESULT"))
    return line.split()[1], line.split()[2]


def _reads(stdout: str) -> int:
    """How many stored derivative entries PROBE read from the cache."""
    return int(next(ln for ln in stdout.splitlines() if ln.startswith("RESULT")).split()[3])


def _entries(cache: Path) -> dict[str, int]:
    """The stored derivative entries: name -> size."""
    return {f.name: f.stat().st_size for f in (cache / "derivatives").glob("*.casadi.z")}


def _run(cache: Path, **env) -> tuple[str, str, str]:
    """(solution hash, Function class, stderr) of PROBE with cache as DELIVERSIM_CACHE."""
    p = subprocess.run(
        [sys.executable, "-c", PROBE], env=_env(cache, **env), capture_output=True, text=True, timeout=600
    )
    assert p.returncode == 0, p.stderr[-2000:]
    _run.reads = _reads(p.stdout)
    return (*_result(p.stdout), p.stderr)


def _libraries(cache: Path) -> dict[str, int]:
    return {f.name: f.stat().st_mtime_ns for f in (cache / "functions").glob("*.so")}


def _leftovers(cache: Path) -> list[str]:
    """Locks, temporary files and build folders still in the cache."""
    return [f.name for f in (cache / "functions").iterdir() if f.name.startswith((".", "cg-"))]


def _wait_for_builds(cache: Path, timeout: float = 600.0) -> None:
    t0 = time.time()
    while _leftovers(cache) and time.time() - t0 < timeout:
        time.sleep(0.5)
    assert not _leftovers(cache), _leftovers(cache)


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    """Two processes start at the same time with an empty cache: each solves in the virtual
    machine, one builds in the background (the lock); then the build is waited for."""
    cache = tmp_path_factory.mktemp("cache")
    pipe = subprocess.PIPE
    procs = [
        subprocess.Popen([sys.executable, "-c", PROBE], env=_env(cache), stdout=pipe, stderr=pipe, text=True)
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=900) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [o[1][-1000:] for o in outs]
    _wait_for_builds(cache)
    # nothing stored at first: the first to get there derived (the other may read its entry)
    assert min(_reads(o[0]) for o in outs) == 0
    return cache, [(*_result(o[0]), o[1]) for o in outs]


def test_first_runs_build_once_in_the_background_and_say_so(first_run):
    cache, runs = first_run
    assert {kind for _, kind, _ in runs} == {"SXFunction"}
    assert len({bits for bits, _, _ in runs}) == 1
    assert all(err.count("compiling the problems' derivatives for this body") == 1 for _, _, err in runs)
    libs = _libraries(cache)
    assert len(libs) == N_LIBRARIES and sum(n.startswith("sample_") for n in libs) == 3
    assert not list(cache.rglob("cg-*"))  # no build folder left either
    # the lift's derivatives stored once (both processes wrote the same entry), nothing half-written
    assert len(_entries(cache)) == 1 and not list((cache / "derivatives").glob(".*"))


def test_second_run_loads_without_rebuilding_and_gives_the_same_bits(first_run):
    cache, runs = first_run
    before = _libraries(cache)
    stored_before = _entries(cache)
    again, kind, err = _run(cache)
    assert kind == "External" and "compiling" not in err and _run.reads == 1
    assert _libraries(cache) == before and _entries(cache) == stored_before  # nothing rewritten
    assert again == runs[0][0]


def test_uncompiled_and_compilerless_runs_give_the_same_bits(first_run, tmp_path):
    bits = first_run[1][0][0]
    vm, kind, err = _run(tmp_path / "off", DELIVERSIM_COMPILE="0")
    assert (vm, kind) == (bits, "SXFunction") and "compiling" not in err
    assert not (tmp_path / "off" / "functions").exists() and not (tmp_path / "off" / "derivatives").exists()
    none, kind, err = _run(tmp_path / "nocc", CC=str(tmp_path / "no-such-compiler"))
    assert (none, kind) == (bits, "SXFunction")
    assert err.count("are not compiled") == 1  # said once, not per Function


def test_cached_mode_loads_what_the_cache_has_and_builds_nothing(first_run, tmp_path):
    """DELIVERSIM_COMPILE=cached (the test suite's): the libraries there are loaded, none
    missing is built, and nothing is said."""
    cache, runs = first_run
    before = _libraries(cache)
    loaded, kind, err = _run(cache, DELIVERSIM_COMPILE="cached")
    assert (loaded, kind) == (runs[0][0], "External") and _libraries(cache) == before and _run.reads == 1
    vm, kind, err2 = _run(tmp_path / "empty", DELIVERSIM_COMPILE="cached")
    assert (vm, kind) == (runs[0][0], "SXFunction") and "compiling" not in err + err2 and _run.reads == 0
    assert not list((tmp_path / "empty").rglob("*.so")) and not list((tmp_path / "empty").rglob(".*building"))
    assert not (tmp_path / "empty" / "derivatives").exists()


def test_another_body_gets_its_own_libraries_at_once_when_told_to_wait(first_run):
    cache, runs = first_run
    before = _libraries(cache)
    other, kind, _ = _run(cache, PROBE_STATURE="1.60", DELIVERSIM_COMPILE="wait")
    assert kind == "External" and other != runs[0][0] and not _leftovers(cache)
    after = _libraries(cache)
    assert set(before) < set(after) and len(after) == 2 * len(before)
    assert len(_entries(cache)) == 2 and _run.reads == 0  # its own derivatives, derived and stored


def test_a_damaged_entry_is_derived_again_and_replaced(first_run, tmp_path):
    cache, runs = first_run
    damaged = tmp_path / "damaged"
    shutil.copytree(cache, damaged)
    whole = _entries(cache)
    for entry in (damaged / "derivatives").glob("*.casadi.z"):
        entry.write_bytes(entry.read_bytes()[: entry.stat().st_size // 2])
    bits, _, _ = _run(damaged)
    assert bits == runs[0][0] and _run.reads == 0
    assert sum(_entries(damaged)[n] == size for n, size in whole.items()) == 1  # the lift's, whole again
    _run(damaged)
    assert _run.reads == 1


def test_the_oldest_entries_go_beyond_the_size_cap(tmp_path):
    for k, age in enumerate((30, 10, 20)):
        f = tmp_path / f"cheap_fg-{k}.casadi.z"
        f.write_bytes(b"0" * 1000)
        os.utime(f, (time.time() - age, time.time() - age))
    stored._prune(tmp_path, 2500)
    assert sorted(f.name for f in tmp_path.iterdir()) == ["cheap_fg-1.casadi.z", "cheap_fg-2.casadi.z"]


def test_a_changed_code_key_names_new_files(monkeypatch):
    x = ca.SX.sym("x")
    fn = ca.Function("probe_fn_0123456789ab", [x], [x**2])
    path, entry = compiled.library_path(fn), stored.entry_path(fn)
    monkeypatch.setattr(compiled, "_code_key", lambda: b"another version")
    monkeypatch.setattr(stored, "_code_key", lambda: b"another version")
    assert compiled.library_path(fn) != path and stored.entry_path(fn) != entry
    other = ca.Function("probe_fn_0123456789ab", [x], [x**3])  # same name, another graph
    assert stored.entry_path(other) != stored.entry_path(fn)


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
