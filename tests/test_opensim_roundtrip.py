"""A second engine: OpenSim's InverseDynamicsTool on the exported .osim, motion and loads
reproduces the predicted joint torques (within 1 % of each joint's peak)."""

from __future__ import annotations

import dataclasses
import importlib.util
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from deliversim.interop import write_opensim
from deliversim.interop.osim_id import opensim_inverse_dynamics, torque_agreement
from deliversim.tasks.lift import solve_lift
from deliversim.tasks.settings import LiftSettings

# Not imported here: OpenSim's bundled CasADi cannot load next to the casadi package (the
# tool runs in a child process). make setup installs the extra, so CI runs these.
pytestmark = pytest.mark.skipif(importlib.util.find_spec("opensim") is None,
                                reason="the opensim extra: pip install -e '.[opensim]'")


@pytest.fixture(scope="module")
def lift(skeleton):
    return solve_lift(skeleton, LiftSettings()).motion


@pytest.fixture(scope="module")
def lift_tau(lift):
    return opensim_inverse_dynamics(lift)


def test_osim_holds_the_skeletons_bodies_masses_and_the_box(lift, skeleton, tmp_path):
    paths = write_opensim(tmp_path, lift)
    root = ET.parse(paths["model"]).getroot()
    masses = {b.get("name"): float(b.findtext("mass")) for b in root.iter("Body")}
    assert masses["box"] == pytest.approx(lift.box_mass[0])
    assert sum(masses.values()) == pytest.approx(skeleton.total_mass + lift.box_mass[0], rel=1e-9)
    assert {"calcn_r", "calcn_l", "toes_r", "toes_l", "pelvis", "trunk"} <= set(masses)
    coords = {c.get("name") for c in root.iter("Coordinate")}
    assert len(coords) == 14


def test_grf_mot_comments_hold_no_metadata_key(lift, tmp_path):
    """OpenSim reads any header line with '=' as a key = value pair."""
    text = write_opensim(tmp_path, lift)["grf"].read_text().split("endheader")[0]
    assert [ln for ln in text.splitlines() if ln.startswith("#") and "=" in ln] == []


def test_inverse_dynamics_tool_reproduces_the_lift(lift, lift_tau):
    err = torque_agreement(lift, lift_tau)
    assert max(err.values()) < 0.01, err
    bw = lift.skeleton.total_mass * lift.skeleton.gravity
    assert np.abs(lift_tau[:, :3]).max() < 0.01 * bw  # no root force: the loads balance


def test_an_altered_torque_is_caught(lift, lift_tau):
    tau = lift.tau.copy()
    k = len(tau) // 2
    tau[k, 7] += 0.02 * np.abs(tau[:, 7]).max()  # knee_r, 2 % of its peak at one sample
    err = torque_agreement(dataclasses.replace(lift, tau=tau), lift_tau)
    assert err["knee_r"] > 0.01
    assert max(v for j, v in err.items() if j != "knee_r") < 0.01


@pytest.mark.slow
def test_inverse_dynamics_tool_reproduces_the_default_delivery(skeleton):
    from deliversim.tasks.deliver import DeliverySettings, solve_delivery

    motion = solve_delivery(skeleton, DeliverySettings.for_model("thesis")).motion
    err = torque_agreement(motion, opensim_inverse_dynamics(motion))
    assert max(err.values()) < 0.01, err
