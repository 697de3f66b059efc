"""Solving independent phases at the same time in threads: the fallback of
deliversim.tasks.workers where it cannot fork (a daemonic Dask worker, not Linux).

CasADi releases Python's GIL while IPOPT runs and every phase has its own solver, but
IPOPT (3.14) serialises its calls into MUMPS, which is not thread-safe, so two threads
overlap only in the function evaluations (about 15 % of a walking phase's solve). The rest
of what CasADi does from Python (building a problem, evaluating a Function that two phases
share) is not thread-safe either, so a worker runs holding LOCK (``exclusive``) and lets go
of it only inside an IPOPT solve (``solver_running``). DELIVERSIM_THREADS sets the number
of workers, threads or processes (default: 2, or 1 on a one-core machine; 1 solves the
phases one after the other).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

from deliversim.cli_errors import UsageError

ENV = "DELIVERSIM_THREADS"
LOCK = threading.Lock()
_local = threading.local()


def n_threads() -> int:
    """Worker threads for independent phases: DELIVERSIM_THREADS, default min(2, CPUs)."""
    raw = os.environ.get(ENV)
    if raw is None:
        return min(2, os.cpu_count() or 1)
    try:
        n = int(raw)
    except ValueError:
        n = 0
    if n < 1:
        raise UsageError(f"{ENV} must be a positive integer, got {raw!r}")
    return n


def pool(workers: int | None = None) -> ThreadPoolExecutor:
    """A pool of `workers` threads (None: n_threads())."""
    return ThreadPoolExecutor(max_workers=workers or n_threads(), thread_name_prefix="deliversim-phase")


def exclusive(fn: Callable, *args, **kwargs):
    """fn(*args, **kwargs) holding LOCK, except inside its IPOPT solves."""
    with LOCK:
        _local.held = True
        try:
            return fn(*args, **kwargs)
        finally:
            _local.held = False


@contextmanager
def solver_running() -> Iterator[None]:
    """Around an IPOPT solve: lets other workers run while it does (no-op outside ``exclusive``)."""
    if not getattr(_local, "held", False):
        yield
        return
    LOCK.release()
    try:
        yield
    finally:
        LOCK.acquire()
