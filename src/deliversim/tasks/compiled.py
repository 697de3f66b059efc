"""The per-sample Functions compiled to C and cached across runs (issue 17).

The expensive part of every phase problem is a handful of per-sample Functions (the
coordinate map and inverse dynamics, their Jacobian and the Hessian of mu . W:
deliversim.tasks.assembly), the same for every phase with the same body and leg map.
Each is generated as C by CasADi, compiled with the system C compiler (``CC``, else
``cc``/``gcc``, ``-O1``) into the cache folder (``deliversim.cache``: ``DELIVERSIM_CACHE``
moves it, ``deliversim cache clear`` empties it) and loaded with ``casadi.external``:
the Hessian evaluates about ten times faster than in CasADi's virtual machine, with the
same arithmetic, so the solutions are the same bit for bit (docs/findings/performance.md).

A library not yet in the cache is built in the background by a detached compiler process
(gcc needs ~20 s for the largest), while this run uses the virtual machine; the next run
loads it. ``DELIVERSIM_COMPILE=wait`` compiles first and uses the result at once (the
benchmarks), ``cached`` loads what the cache has and builds nothing (the test suite),
``0`` never compiles. The file name is a hash of the Function itself (its name carries the
hash of its graph: the body and the map), of this code and of the CasADi version, so a
stale library is never loaded. A lock file per library keeps two processes from building
it at once; the compiler writes a temporary file that is renamed into place. Without a
compiler the virtual machine runs everything, and that is said once.
"""

from __future__ import annotations

import functools
import hashlib
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca

import deliversim
from deliversim.cache import cache_dir

# "1" (default): in the background; "wait": now; "cached": load what the cache has, build
# nothing (the test suite, after building the thesis body's); "0": never
ENV_SWITCH = "DELIVERSIM_COMPILE"
CFLAGS = ("-O1", "-shared", "-fPIC")
STALE_LOCK_S = 900.0  # a lock older than this is from a build that died
_SOURCES = (Path(__file__).with_name("assembly.py"), Path(__file__))


def mode() -> str:
    """'background', 'wait', 'cached' or 'off' (from DELIVERSIM_COMPILE)."""
    v = os.environ.get(ENV_SWITCH, "1").strip().lower()
    return {"0": "off", "wait": "wait", "cached": "cached"}.get(v, "background")


@functools.cache
def _code_key() -> bytes:
    parts = [deliversim.__version__, ca.__version__, sys.platform, " ".join(CFLAGS)]
    return "\n".join(parts).encode() + b"".join(p.read_bytes() for p in _SOURCES)


def library_path(fn: ca.Function) -> Path:
    """Where fn's library lives: keyed by its name, which carries the hash of the graph it
    derives from (deliversim.tasks.assembly.sample_functions), and by this code."""
    h = hashlib.sha256(_code_key() + fn.name().encode())
    return cache_dir() / "functions" / f"{fn.name()}-{h.hexdigest()[:12]}.so"


def _compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc or not shutil.which(cc):
        raise OSError(f"no C compiler ({cc or 'cc, gcc'}) on PATH")
    return cc


@functools.cache
def _say_once(message: str) -> None:
    print(f"deliversim: {message}", file=sys.stderr)


def _claim(path: Path) -> bool:
    """Take the build lock of path's library (False: another process holds a fresh one)."""
    lock = path.with_name(f".{path.name}.building")
    lock.parent.mkdir(parents=True, exist_ok=True)
    try:
        if time.time() - lock.stat().st_mtime > STALE_LOCK_S:
            lock.unlink(missing_ok=True)
    except FileNotFoundError:
        pass
    try:
        os.close(os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        return True
    except FileExistsError:
        return False


def _script(cc: str, jobs: list[tuple[Path, Path]], workdir: Path) -> str:
    """A shell script compiling each (source, library) to a temporary name, renaming it into
    place and dropping its lock; then removing workdir."""
    lines = []
    for src, lib in jobs:
        tmp = lib.with_name(f".{lib.name}.{os.getpid()}.tmp")
        lock = lib.with_name(f".{lib.name}.building")
        cmd = " ".join(shlex.quote(a) for a in (cc, *CFLAGS, str(src), "-o", str(tmp)))
        lines.append(f"({cmd} && mv -f {shlex.quote(str(tmp))} {shlex.quote(str(lib))}; "
                     f"rm -f {shlex.quote(str(tmp))} {shlex.quote(str(lock))}) &")
    lines += ["wait", f"rm -rf {shlex.quote(str(workdir))}"]
    return "\n".join(lines)


def build(functions: list[ca.Function], wait: bool) -> None:
    """Generate each Function as C and compile it into the cache, in parallel; in a
    detached process unless wait. OSError when there is no compiler."""
    cc = _compiler()
    todo = [(f, library_path(f)) for f in functions]
    todo = [(f, p) for f, p in todo if not p.exists() and _claim(p)]
    if not todo:
        return
    workdir = Path(tempfile.mkdtemp(prefix="cg-", dir=todo[0][1].parent))
    jobs = []
    for f, lib in todo:
        cg = ca.CodeGenerator(f"{f.name()}.c", {"with_header": False})
        cg.add(f)
        cg.generate(str(workdir) + os.sep)
        jobs.append((workdir / f"{f.name()}.c", lib))
    cmd = ["sh", "-c", _script(cc, jobs, workdir)]
    if wait:
        subprocess.run(cmd, check=False, capture_output=True)
    else:
        subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)


def _wait_for_others(functions) -> None:
    """Until no library of functions is missing while its build lock is held."""
    for f in functions:
        lib = library_path(f)
        lock = lib.with_name(f".{lib.name}.building")
        while not lib.exists() and lock.exists() and time.time() - lock.stat().st_mtime < STALE_LOCK_S:
            time.sleep(0.2)


def compiled(functions: tuple[ca.Function, ...]) -> tuple[ca.Function, ...]:
    """The compiled versions of functions (SX, uniquely named) where the cache has them all;
    else the functions themselves, with their build started (see the module docstring)."""
    how = mode()
    if how == "off":
        return functions
    missing = [f for f in functions if not library_path(f).exists()]
    if missing and how == "cached":
        return functions
    if missing:
        try:
            build(missing, wait=how == "wait")
        except OSError as e:
            _say_once(f"the problems' derivatives are not compiled ({e}); CasADi's virtual machine runs them")
            return functions
        if how != "wait":
            _say_once(f"compiling the problems' derivatives for this body in the background (cached in "
                      f"{cache_dir()}; this run uses CasADi's virtual machine, the next ones the compiled code)")
            return functions
        _wait_for_others(functions)
    if any(not library_path(f).exists() for f in functions):  # the build failed
        _say_once("compiling the problems' derivatives failed; CasADi's virtual machine runs them")
        return functions
    return tuple(ca.external(f.name(), str(library_path(f))) for f in functions)
