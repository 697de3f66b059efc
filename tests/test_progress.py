"""Solver progress on stderr: silent by default, one counted line per phase while reporting."""

from __future__ import annotations

import casadi as ca

from deliversim.tasks import progress


def _iterate(printer):
    printer.call({"x": ca.DM.zeros(2), "f": 1.5, "g": ca.DM.zeros(1), "lam_x": ca.DM.zeros(2),
                  "lam_g": ca.DM.zeros(1), "lam_p": ca.DM.zeros(0)})


def test_progress_is_silent_outside_reporting_and_counts_per_phase(capsys):
    printer = progress.IterationPrinter(2, 1, 0)
    _iterate(printer)
    progress.phase("lift")  # no effect outside reporting
    assert capsys.readouterr().err == ""
    with progress.reporting("deliver"):
        progress.phase("lift")
        _iterate(printer)
        _iterate(printer)
        progress.phase("carry")
        _iterate(printer)
    err = capsys.readouterr().err
    assert "solving deliver lift: iteration   2, objective 1.5" in err
    assert "solving deliver carry: iteration   1" in err
    assert err.count("\n") == 2  # one line per phase
    _iterate(printer)
    assert capsys.readouterr().err == ""


def test_phases_solving_together_share_a_line_without_objectives(capsys):
    """Two solvers reporting into one line (deliversim.tasks.threads): a shared count, and
    no objective, which would alternate between the two problems."""
    a, b = progress.IterationPrinter(2, 1, 0), progress.IterationPrinter(2, 1, 0)
    with progress.reporting("deliver"):
        progress.phase("lift and carry", objective=False)
        _iterate(a)
        _iterate(b)
        progress.phase("unload")
        _iterate(a)
    err = capsys.readouterr().err
    assert "solving deliver lift and carry: iteration   2   " in err
    assert "objective" not in err.split("unload")[0]
    assert "solving deliver unload: iteration   1, objective 1.5" in err
