"""Figures drawn in forked children (deliversim.viz.background): the same files as drawn in
the caller, failures reported, and the in-process fallback."""

from __future__ import annotations

import multiprocessing
from pathlib import Path

import pytest

from deliversim.motion.fixtures import arm_raise
from deliversim.viz import write_figures
from deliversim.viz.background import FigureJobs, can_fork


@pytest.fixture(scope="module")
def lift(skeleton):
    return arm_raise(skeleton, duration=0.4, rate=50.0)


def _files(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*.png"))}


def test_children_write_the_same_pngs_as_the_caller(lift, tmp_path, monkeypatch):
    assert can_fork(), "this machine (Linux, 2 CPUs) draws in children"
    jobs = FigureJobs()
    jobs.submit(write_figures, lift, tmp_path / "forked" / "real", time_axis="real")
    jobs.submit(write_figures, lift, tmp_path / "forked" / "phase", time_axis="phase")
    jobs.wait()
    write_figures(lift, tmp_path / "here" / "real", time_axis="real")
    write_figures(lift, tmp_path / "here" / "phase", time_axis="phase")
    forked, here = _files(tmp_path / "forked"), _files(tmp_path / "here")
    assert len(forked) == 7 and forked == here  # byte for byte (the stick figure only on the real axis)


def _fail(path: Path) -> None:
    path.write_text("started")
    raise ValueError("no such quantity")


def test_a_failed_child_is_reported_after_all_have_ended(lift, tmp_path):
    jobs = FigureJobs()
    jobs.submit(_fail, tmp_path / "bad.txt")
    jobs.submit(write_figures, lift, tmp_path / "good", time_axis="real")
    with pytest.raises(RuntimeError, match="_fail: ValueError: no such quantity"):
        jobs.wait()
    assert len(list((tmp_path / "good").glob("*.png"))) == 4  # the other job finished


def test_switched_off_or_in_a_daemon_the_caller_draws(lift, tmp_path, monkeypatch):
    monkeypatch.setenv("DELIVERSIM_FIGURE_PROCESSES", "0")
    assert not can_fork()
    jobs = FigureJobs()
    jobs.submit(write_figures, lift, tmp_path / "a", time_axis="real")
    assert len(list((tmp_path / "a").glob("*.png"))) == 4  # drawn at once, before wait
    jobs.wait()
    monkeypatch.delenv("DELIVERSIM_FIGURE_PROCESSES")
    monkeypatch.setattr(multiprocessing.current_process(), "daemon", True, raising=False)
    assert not can_fork()
