"""Figures drawn in forked child processes while the caller goes on.

A run folder's PNGs take most of its writing time (matplotlib draws on one core); on a
machine with two cores they are drawn beside the validation, the CSV and the OpenSim
files. ``FigureJobs.submit(fn, ...)`` runs fn in a forked child (fn writes its files and
returns nothing); ``wait()`` joins them all and raises if one failed. Before the first fork
this process draws one tiny figure (``warm_up``, 0.05 s): the fonts it loads and the caches
it fills are inherited by every child, which would otherwise each pay 0.07-0.3 s for them. Where forking is not
possible or not useful (not Linux, one CPU, inside a daemonic worker such as a Dask
process), fn runs at once in the caller: the same files either way.
"""

from __future__ import annotations

import functools
import io
import multiprocessing
import os
import sys
import traceback
from collections.abc import Callable


def can_fork() -> bool:
    """Whether submitted jobs run in child processes here."""
    return (sys.platform.startswith("linux") and (os.cpu_count() or 1) > 1
            and not multiprocessing.current_process().daemon
            and os.environ.get("DELIVERSIM_FIGURE_PROCESSES", "1") != "0")


@functools.cache
def warm_up() -> None:
    """Draw a tiny figure with a title, tick labels, a text and a line into memory, once."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(2, 2))
    ax = fig.subplots()
    ax.plot([0.0, 1.0], [0.0, 1.0])
    ax.set_title("Knee 1.0")
    ax.set_xlabel("time (s)")
    ax.text(0.5, 0.5, "lift", fontsize=8)
    fig.savefig(io.BytesIO(), format="png", dpi=40)


def _child(conn, fn: Callable, args: tuple, kwargs: dict) -> None:
    try:
        fn(*args, **kwargs)
        conn.send("")
    except BaseException as e:  # noqa: BLE001 (reported to the parent, which raises)
        conn.send(f"{type(e).__name__}: {e}\n{traceback.format_exc(limit=4)}")
    finally:
        conn.close()


class FigureJobs:
    """Jobs writing files in forked children; see the module docstring."""

    def __init__(self) -> None:
        self._running: list[tuple[multiprocessing.Process, object, str]] = []
        self._fork = can_fork()

    def submit(self, fn: Callable, *args, **kwargs) -> None:
        if not self._fork:
            fn(*args, **kwargs)
            return
        warm_up()
        ctx = multiprocessing.get_context("fork")
        recv, send = ctx.Pipe(duplex=False)
        p = ctx.Process(target=_child, args=(send, fn, args, kwargs), daemon=True)
        p.start()
        send.close()
        self._running.append((p, recv, getattr(fn, "__name__", "job")))

    def wait(self) -> None:
        """Join every job; RuntimeError naming the first that failed (after all have ended)."""
        errors = []
        for p, recv, name in self._running:
            try:
                msg = recv.recv()
            except EOFError:
                msg = "the process ended without a word"
            p.join()
            if msg or p.exitcode != 0:
                errors.append(f"{name}: {msg or f'exit code {p.exitcode}'}")
        self._running.clear()
        if errors:
            raise RuntimeError("drawing the figures failed: " + errors[0].splitlines()[0])
