"""Two phases solved at once in two processes (deliversim.tasks.workers): a real lift
solved in the forked child comes back whole, failures come back as failures."""

from __future__ import annotations

import contextlib
import os
import threading

import numpy as np
import pytest

from deliversim.tasks import progress, workers
from deliversim.tasks.lift import SolveFailedError, lift_problem, solve_lift
from deliversim.tasks.settings import LiftSettings

pytestmark = pytest.mark.skipif(not workers.can_fork(2), reason="forks only on Linux")


@pytest.fixture(scope="module")
def lift_pb(skeleton):
    return lift_problem(skeleton, LiftSettings().numerics, False)


def test_a_phase_solved_in_the_child_comes_back_with_this_process_s_problem(skeleton, lift_pb):
    """The child's lift is IPOPT's answer (the same bits as here), with this process's
    compiled problem and skeleton re-attached (they do not pickle); b runs here."""
    here = solve_lift(skeleton, LiftSettings(), phase="lift")
    child, pid = workers.both(lambda: (solve_lift(skeleton, LiftSettings(), phase="lift"), os.getpid()),
                              os.getpid, skeleton, [lift_pb], 2)
    lift, child_pid = child
    assert child_pid != pid == os.getpid()  # a ran in another process, b in this one
    assert lift.problem is lift_pb and lift.motion.skeleton is skeleton
    assert lift.result.success and lift.result.iterations == here.result.iterations
    np.testing.assert_array_equal(lift.motion.q, here.motion.q)
    np.testing.assert_array_equal(lift.result.lam_g, here.result.lam_g)


def _failed(skeleton, phase):
    """A real IPOPT result judged failed (a violation tolerance nothing meets), raised."""
    o = solve_lift(skeleton, LiftSettings(), phase="lift")
    r = o.problem.solve(o.params, o.result.x, violation_tol=-1.0)
    raise SolveFailedError(phase, r)


def test_a_failed_solve_in_the_child_is_raised_here_with_its_result(skeleton, lift_pb):
    with pytest.raises(SolveFailedError, match="lift solve failed") as err:
        workers.both(lambda: _failed(skeleton, "lift"), lambda: None, skeleton, [lift_pb], 2)
    assert err.value.phase == "lift" and not err.value.result.success
    assert err.value.result.status == "Solve_Succeeded"  # IPOPT's word, judged by the violation check


def test_an_error_in_the_child_is_one_line_here(skeleton):
    with pytest.raises(RuntimeError, match="ZeroDivisionError: division by zero"):
        workers.both(lambda: 1 / 0, lambda: None, skeleton, [], 2)


def test_a_failure_here_stops_the_child_at_once(skeleton):
    import time

    t = time.perf_counter()
    with pytest.raises(SolveFailedError, match="carry solve failed"):
        workers.both(lambda: time.sleep(60), lambda: _failed(skeleton, "carry"), skeleton, [], 2)
    assert time.perf_counter() - t < 30


def test_one_worker_runs_both_here_one_after_the_other(skeleton):
    assert workers.both(os.getpid, os.getpid, skeleton, [], 1) == (os.getpid(), os.getpid())


def test_the_two_processes_count_iterations_on_one_line(skeleton, lift_pb, capfd):
    """Both processes' IPOPT iterations add up in the shared progress line."""
    with progress.reporting("deliver"):
        progress.phase("lift and carry", objective=False)
        workers.both(lambda: solve_lift(skeleton, LiftSettings(duration=0.9), phase="lift"),
                     lambda: solve_lift(skeleton, LiftSettings(duration=1.1), phase="lift"), skeleton, [lift_pb], 2)
    err = capfd.readouterr().err
    counts = [int(part.split("iteration")[1].split()[0]) for part in err.split("\r") if "iteration" in part]
    assert counts == sorted(counts) and counts[-1] == len(counts) >= 2


@contextlib.contextmanager
def _beside_a_thread(daemon: bool):
    """One more thread running, idle (daemon or not), while the block runs."""
    stop = threading.Event()
    other = threading.Thread(target=stop.wait, daemon=daemon)
    other.start()
    try:
        yield
    finally:
        stop.set()
        other.join()


def test_beside_a_running_thread_both_run_in_threads(skeleton):
    """A fork would copy only this thread (and any lock the other one holds): threads."""
    before = workers.can_fork(2)
    with _beside_a_thread(daemon=False):
        assert not workers.can_fork(2)
        assert workers.both(os.getpid, os.getpid, skeleton, [], 2) == (os.getpid(), os.getpid())
    assert workers.can_fork(2) == before


def test_an_idle_daemon_thread_does_not_stop_the_fork(skeleton):
    """The thread Dask leaves behind (its offload thread) is a daemon waiting on its queue."""
    with _beside_a_thread(daemon=True):
        assert workers.can_fork(2)
        child, here = workers.both(os.getpid, os.getpid, skeleton, [], 2)
    assert child != here == os.getpid()


def test_threads_solving_with_one_problem_take_turns(skeleton, lift_pb):
    """Two threads solving with the same compiled problem (its CasADi work memory is its
    own) give what one after the other gives, instead of crashing."""
    settings = LiftSettings(duration=0.9), LiftSettings(duration=1.1)
    alone = [solve_lift(skeleton, s, phase="lift") for s in settings]
    with _beside_a_thread(daemon=False):
        a, b = workers.both(*(lambda s=s: solve_lift(skeleton, s, phase="lift") for s in settings),
                            skeleton, [lift_pb], 2)
    for got, want in zip((a, b), alone, strict=True):
        assert got.problem is want.problem is lift_pb
        np.testing.assert_array_equal(got.motion.q, want.motion.q)
