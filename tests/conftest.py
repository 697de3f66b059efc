"""Shared fixtures: the packaged Skeleton, its CasADi Functions and its MuJoCo twin."""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np
import pytest

import deliversim
from deliversim.dynamics import dynamics_functions

# The suite runs the per-sample Functions in CasADi's virtual machine: compiling them
# (deliversim.tasks.compiled) gives the same solutions bit for bit, and on a fresh machine
# the background builds for every body the tests use would compete with the tests for the
# cores. tests/test_compiled.py compiles for real, with its own cache folders.
os.environ.setdefault("DELIVERSIM_COMPILE", "0")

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
