"""The per-sample Functions compiled to C once and cached across runs (issue 17).

The expensive part of every phase problem is a handful of per-sample Functions (the
coordinate map and inverse dynamics, their Jacobian and the Hessian of mu . W:
deliversim.tasks.assembly), the same for every phase with the same body and leg map.
Each is generated as C by CasADi, compiled with the system C compiler (``CC``, else
``cc``/``gcc``; ``-O1``: as fast as ``-O2`` here and four times quicker to build) into the
cache folder (``deliversim.cache``: ``DELIVERSIM_CACHE`` moves it, ``deliversim cache
clear`` empties it) and loaded with ``casadi.external``: about ten times faster than
CasADi's virtual machine (docs/findings/performance.md). The file name is a hash of the
Function itself (its serialised graph), of this package's code that derives it and of the
CasADi version, so a changed body, map or code gets a new file and a stale one is never
loaded. Two processes that build the same file at once each write a temporary file and
rename it into place. Without a compiler, or with ``DELIVERSIM_COMPILE=0``, the Functions
run in CasADi's virtual machine (the same arithmetic) and this is said once on stderr.
"""

from __future__ import annotations

import functools
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import casadi as ca

import deliversim
from deliversim.cache import cache_dir, publish, temporary_sibling

ENV_SWITCH = "DELIVERSIM_COMPILE"  # "0": never compile, use CasADi's virtual machine
CFLAGS = ("-O1", "-shared", "-fPIC")
_SOURCES = (Path(__file__).with_name("assembly.py"), Path(__file__))
_LOCK = threading.Lock()
_BUILDING: dict[Path, threading.Lock] = {}


def enabled() -> bool:
    return os.environ.get(ENV_SWITCH, "1") != "0"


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
    if not cc:
        raise OSError("no C compiler (cc, gcc) on PATH")
    return cc


def build(fn: ca.Function, path: Path) -> Path:
    """Generate fn as C and compile it to path (atomically); OSError when that fails."""
    cc = _compiler()
    with tempfile.TemporaryDirectory(prefix="deliversim-cg-") as d:
        src = Path(d) / f"{fn.name()}.c"
        cg = ca.CodeGenerator(src.name, {"with_header": False})
        cg.add(fn)
        cg.generate(d + os.sep)
        tmp = temporary_sibling(path)
        try:
            subprocess.run([cc, *CFLAGS, str(src), "-o", str(tmp)], check=True, capture_output=True, text=True)
        except subprocess.CalledProcessError as e:
            tmp.unlink(missing_ok=True)
            last = e.stderr.strip().splitlines()[-1] if e.stderr.strip() else str(e)
            raise OSError(f"{cc} failed: {last}") from e
        except OSError:
            tmp.unlink(missing_ok=True)
            raise
    publish(tmp, path)
    return path


@functools.cache
def _say_once(message: str) -> None:
    print(f"deliversim: {message}", file=sys.stderr)


def _path_lock(path: Path) -> threading.Lock:
    with _LOCK:
        return _BUILDING.setdefault(path, threading.Lock())


def _load(fn: ca.Function) -> ca.Function:
    path = library_path(fn)
    with _path_lock(path):  # threads of one process build a file once
        if not path.exists():
            build(fn, path)
    return ca.external(fn.name(), str(path))


def compiled(functions: tuple[ca.Function, ...]) -> tuple[ca.Function, ...]:
    """The compiled, cached versions of functions (SX, uniquely named), built in parallel
    on first use with a progress line; the functions themselves when compiling is off or
    fails."""
    if not enabled():
        return functions
    if any(not library_path(f).exists() for f in functions):
        print(
            f"deliversim: compiling the per-sample derivatives {functions[0].name()} for this body and leg "
            f"map (once, ~20 s; cached in {cache_dir()})",
            file=sys.stderr,
        )
    try:
        with ThreadPoolExecutor(max_workers=max(1, min(len(functions), os.cpu_count() or 1))) as pool:
            return tuple(pool.map(_load, functions))
    except OSError as e:
        _say_once(f"the problems' derivatives are not compiled ({e}); CasADi's virtual machine runs them (slower)")
        return functions
