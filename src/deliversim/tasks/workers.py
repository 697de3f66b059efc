"""Two independent phases solved at once, in two processes (deliversim.tasks.deliver).

IPOPT 3.14 serialises its calls into MUMPS across the threads of a process (MUMPS is not
thread-safe), and the factorisations are most of a walking phase's solve (about 85 % of
the carrying step's: docs/findings/performance.md), so two phases in two threads barely
overlap. ``both(a, b)`` runs a() in a forked child and b() in this process at the same
time. The child inherits the solvers built before the fork (deliver.prepare), solves, and
sends its result back pickled, with the compiled problems and the skeleton left out (they
do not pickle, and are this process's own objects): ``both`` puts this process's back.

Where forking is not possible or not wanted (not Linux, one CPU, inside a daemonic worker
such as a Dask process, beside other running non-daemon threads, DELIVERSIM_THREADS=1),
threads as before (deliversim.tasks.threads).
"""

from __future__ import annotations

import multiprocessing
import sys
import threading
from collections.abc import Callable
from dataclasses import replace

from deliversim.model.skeleton import Skeleton
from deliversim.tasks import progress, threads
from deliversim.tasks.lift import PhaseOutcome, SolveFailedError
from deliversim.tasks.problem import CompiledPhase


def can_fork(workers: int) -> bool:
    """Whether both() runs its first job in a child process here: on Linux, with more than
    one worker, not inside a daemonic process, and with no other non-daemon Python thread
    running. A fork copies only this thread, and a lock another one holds stays held in the
    child; a running non-daemon thread is someone's work in progress (a thread of
    deliversim.tasks.threads, a caller's), while the daemon threads a library leaves idle
    behind it (Dask's offload thread, a notebook kernel's I/O threads) wait on their own
    queues and hold nothing the child's solve touches."""
    others = [t for t in threading.enumerate() if t is not threading.current_thread()]
    return (sys.platform.startswith("linux") and workers > 1
            and not multiprocessing.current_process().daemon and all(t.daemon for t in others))


def _detach(value, problems: list[CompiledPhase]):
    """value with every PhaseOutcome's problem replaced by its index in problems and its
    motion's skeleton by None (tuples and lists walked)."""
    if isinstance(value, PhaseOutcome):
        index = next((i for i, p in enumerate(problems) if p is value.problem), None)
        if value.problem is not None and index is None:
            raise RuntimeError(f"phase {value.seed_kind!r} was solved by a problem that was not built before the fork")
        return replace(value, problem=index, motion=replace(value.motion, skeleton=None))
    if isinstance(value, tuple | list):
        return type(value)(_detach(v, problems) for v in value)
    return value


def _attach(value, problems: list[CompiledPhase], skel: Skeleton):
    """The inverse of _detach in this process."""
    if isinstance(value, PhaseOutcome):
        pb = None if value.problem is None else problems[value.problem]
        return replace(value, problem=pb, motion=replace(value.motion, skeleton=skel))
    if isinstance(value, tuple | list):
        return type(value)(_attach(v, problems, skel) for v in value)
    return value


def _child(conn, fn: Callable, problems: list[CompiledPhase]) -> None:
    try:
        conn.send(("ok", _detach(fn(), problems)))
    except SolveFailedError as e:
        conn.send(("failed", e.phase, e.result))
    except BaseException as e:  # noqa: BLE001 (reported to the parent, which raises)
        conn.send(("error", f"{type(e).__name__}: {e}"))
    finally:
        conn.close()


def both(a: Callable, b: Callable, skel: Skeleton, problems: list[CompiledPhase], workers: int) -> tuple:
    """(a(), b()), computed at the same time: a in a forked child when can_fork(workers),
    else in a thread (one after the other with workers 1). problems: every CompiledPhase a
    may solve with, built before this call. An error in b is raised at once (a stopped), a
    SolveFailedError in a is raised here as itself, any other error in a as a RuntimeError
    of one line."""
    if not can_fork(workers):
        with threads.pool(workers) as pool:
            ja, jb = pool.submit(threads.exclusive, a), pool.submit(threads.exclusive, b)
            return ja.result(), jb.result()
    ctx = multiprocessing.get_context("fork")
    with progress.shared_count(ctx):
        return _fork_both(ctx, a, b, skel, problems)


def _fork_both(ctx, a: Callable, b: Callable, skel: Skeleton, problems: list[CompiledPhase]) -> tuple:
    recv, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_child, args=(send, a, problems), daemon=True)
    child.start()
    send.close()
    msg = None
    try:
        out_b = b()
        try:
            msg = recv.recv()
        except EOFError:
            child.join()
            msg = ("error", f"the solving process ended without a word (exit code {child.exitcode})")
    finally:
        if msg is None:
            child.terminate()  # b raised: a's result is not wanted
        child.join()
    if msg[0] == "failed":
        raise SolveFailedError(msg[1], msg[2])
    if msg[0] == "error":
        raise RuntimeError(msg[1])
    return _attach(msg[1], problems, skel), out_b
