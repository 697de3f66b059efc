"""One-line solver progress on stderr (IPOPT iteration, objective, constraint violation).

A single CasADi iteration callback is wired into every compiled phase; it prints only while
``reporting(label)`` is active, so tests and library calls stay silent.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator

import casadi as ca

_state = {"label": None, "iter": 0, "base": None, "objective": True, "shared": None}


class IterationPrinter(ca.Callback):
    """Receives IPOPT's iterates (nlpsol outputs); prints while a label is set."""

    def __init__(self, nx: int, ng: int, np_: int):
        ca.Callback.__init__(self)
        self._sizes = {"x": nx, "f": 1, "g": ng, "lam_x": nx, "lam_g": ng, "lam_p": np_}
        self.construct("deliversim_progress", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self._sizes[ca.nlpsol_out(i)], 1)

    def eval(self, arg):
        label = _state["label"]
        if label is not None:
            shared = _state["shared"]
            f = f", objective {float(arg[1]):.5g}" if _state["objective"] else ""
            if shared is None:
                _state["iter"] += 1
                _write(label, f)
            else:  # phases solving in two processes count together (shared_count); the
                # write under the lock too, or the other process's next count can come first
                with shared.get_lock():
                    shared.value += 1
                    _state["iter"] = shared.value
                    _write(label, f)
        return [0]


def _write(label: str, objective: str) -> None:
    sys.stderr.write(f"\r  solving {label}: iteration {_state['iter']:3d}{objective}   ")
    sys.stderr.flush()


def phase(name: str, objective: bool = True) -> None:
    """Inside ``reporting``: the next solves belong to phase `name` (own line and count).
    objective False: phases solving at the same time share the line and its count, and
    their objectives are not shown (they would alternate)."""
    if _state["base"] is None:
        return
    if _state["iter"]:
        sys.stderr.write("\n")
    _state["label"], _state["iter"], _state["objective"] = f"{_state['base']} {name}", 0, objective


@contextlib.contextmanager
def shared_count(ctx) -> Iterator[None]:
    """Inside the block the iteration count lives in shared memory (a ctx.Value), so that a
    process forked inside it counts on the same line (deliversim.tasks.workers)."""
    _state["shared"] = ctx.Value("i", _state["iter"])
    try:
        yield
    finally:
        _state["iter"], _state["shared"] = _state["shared"].value, None


@contextlib.contextmanager
def reporting(label: str | None) -> Iterator[None]:
    """Print progress for the solves inside the block (label None: silent)."""
    _state["label"], _state["iter"], _state["base"], _state["objective"] = label, 0, label, True
    try:
        yield
    finally:
        if label is not None:
            sys.stderr.write("\n")
        _state["label"] = _state["base"] = None
