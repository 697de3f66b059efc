"""The cheap expressions' derivative Functions stored across runs (issue 17).

Assembling a phase's NLP (deliversim.tasks.assembly) differentiates its cheap SX
expressions f(x, w, p) and g(x, w, p) symbolically: the gradient, the Jacobians and the
Hessian of the Lagrangian, 1.0 s of a start transition's 1.7 s of assembly. They depend
only on the phase's structure, so they are serialised (CasADi's StringSerializer: the same
graph, so the same bits; zlib-compressed, 0.3-2.2 MB an entry) into the cache folder
(``deliversim.cache``) under a hash of the expressions' own serialisation, of this code
and of the CasADi version, and read back by the next run with the same structure in half
the time. A changed structure hashes to another file; a stale one is never read. Written
to a temporary name and renamed into place: two processes storing the same entry both end
with a whole file. The least recently used entries are deleted while the folder holds more
than MAX_BYTES.

``DELIVERSIM_COMPILE`` governs it as it does the compiled per-sample Functions
(deliversim.tasks.compiled): ``0`` neither reads nor writes, ``cached`` (the test suite)
reads what is there and writes nothing.
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
import zlib
from collections.abc import Callable
from pathlib import Path

import casadi as ca

import deliversim
from deliversim.cache import cache_dir, publish, temporary_sibling
from deliversim.tasks import compiled

_SOURCES = (Path(__file__), Path(__file__).with_name("assembly.py"))
MAX_BYTES = 300e6  # the derivatives folder's size beyond which the oldest entries go
reads = 0  # entries this process has read from the cache (for tests and benchmarks)


@functools.cache
def _code_key() -> bytes:
    parts = [deliversim.__version__, ca.__version__, sys.platform]
    return "\n".join(parts).encode() + b"".join(p.read_bytes() for p in _SOURCES)


def entry_path(key_fn: ca.Function) -> Path:
    """The file of the Functions derived from key_fn (keyed by its whole serialised graph)."""
    h = hashlib.sha256(_code_key() + key_fn.serialize().encode()).hexdigest()[:20]
    return cache_dir() / "derivatives" / f"{key_fn.name()}-{h}.casadi.z"


def derived(key_fn: ca.Function, derive: Callable[[], list[ca.Function]]) -> list[ca.Function]:
    """derive() (Functions of key_fn's graph), read from the cache when it has them, else
    derived and stored there (see the module docstring for when)."""
    how = compiled.mode()
    if how == "off":
        return derive()
    path = entry_path(key_fn)
    if path.exists():
        try:
            functions = list(ca.StringDeserializer(zlib.decompress(path.read_bytes()).decode()).unpack())
            os.utime(path)  # recently used
            global reads
            reads += 1
            return functions
        except (RuntimeError, OSError, zlib.error, UnicodeDecodeError):  # damaged: derive it again
            pass
    functions = derive()
    if how != "cached":
        serializer = ca.StringSerializer()
        serializer.pack(functions)
        try:
            tmp = temporary_sibling(path)
            tmp.write_bytes(zlib.compress(serializer.encode().encode(), 1))
            publish(tmp, path)
            _prune(path.parent, MAX_BYTES)
        except OSError:  # a read-only or full cache: this run still has its Functions
            pass
    return functions


def _prune(folder: Path, max_bytes: float) -> None:
    """Delete the least recently used entries of folder while it holds more than max_bytes."""
    entries = []
    for f in folder.glob("*.casadi.z"):
        try:
            st = f.stat()
        except FileNotFoundError:  # another process pruned it
            continue
        entries.append((st.st_mtime, st.st_size, f))
    total = sum(size for _, size, _ in entries)
    for _, size, f in sorted(entries, key=lambda e: e[0]):
        if total <= max_bytes:
            break
        f.unlink(missing_ok=True)
        total -= size
