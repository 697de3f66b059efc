"""Shared fixtures: the packaged Skeleton, its CasADi Functions and its MuJoCo twin."""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np
import pytest

import deliversim
from deliversim.dynamics import dynamics_functions

# The thesis body's per-sample Functions are compiled once, before the first test (in the
# user's cache: ~90 s on a slow 2-core machine the first time, nothing after), and loaded
# from there ("cached"); every other body the tests use runs in CasADi's virtual machine,
# so that no background build competes with the tests for the cores. Compiled and not,
# the solutions are the same bit for bit (tests/test_compiled.py, which compiles for
# real with its own cache folders). The thesis body's solves then take 1.4-2x less time.
os.environ.setdefault("DELIVERSIM_COMPILE", "cached")


def pytest_sessionstart(session):
    """Compile the thesis body's per-sample Functions (both leg maps) into the cache, then
    go back to loading only."""
    from deliversim.tasks import compiled

    if compiled.mode() != "cached":
        return
    from deliversim.tasks.carry import carry_numerics, carry_problem
    from deliversim.tasks.lift import lift_problem
    from deliversim.tasks.settings import Numerics

    os.environ[compiled.ENV_SWITCH] = "wait"
    try:
        skel = deliversim.load_skeleton()
        lift_problem(skel, Numerics(), False)  # the planted-leg map's Functions
        carry_problem(skel, carry_numerics())  # the walking (foot-space) map's
    finally:
        os.environ[compiled.ENV_SWITCH] = "cached"


REPO = Path(__file__).resolve().parents[1]
MJCF_SCENE = REPO / "mjcf" / "deliversim_skeleton" / "scene.xml"


@pytest.fixture(scope="session")
def skeleton():
    """The frozen Skeleton built from the packaged data file."""
    return deliversim.load_skeleton()


@pytest.fixture(scope="session")
def fns(skeleton):
    """The cached CasADi Functions of the skeleton."""
    return dynamics_functions(skeleton)


@pytest.fixture(scope="session")
def mjcf_scene():
    """Path of the checked-in scene.xml (includes skeleton.xml)."""
    return MJCF_SCENE


@pytest.fixture
def mj_model():
    """A fresh MjModel of the checked-in scene (tests may change masses and flags)."""
    return mujoco.MjModel.from_xml_path(str(MJCF_SCENE))


@pytest.fixture(scope="session")
def sample_states(skeleton):
    """sample_states(rng, n) -> (q, qd, qdd), each (n, 14), q inside the joint limits.

    Global translations within +-0.3 m, global_rot within +-0.5 rad; velocities ~ N(0, 1),
    accelerations ~ N(0, 3^2) (rad, m; /s, /s^2).
    """
    lo, hi = skeleton.q_lower.copy(), skeleton.q_upper.copy()
    lo[:2], hi[:2] = -0.3, 0.3
    lo[2], hi[2] = -0.5, 0.5

    def sample(rng: np.random.Generator, n: int):
        q = rng.uniform(lo, hi, size=(n, lo.size))
        return q, rng.normal(size=q.shape), 3.0 * rng.normal(size=q.shape)

    return sample
