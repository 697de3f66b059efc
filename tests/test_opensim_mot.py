"""OpenSim files of a predicted lift, written and parsed back: header, columns, units, values.

The files are parsed twice: with deliversim.interop.read_mot and with a few lines of plain
text handling here, so a bug shared by writer and reader cannot hide.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from deliversim.dynamics.functions import CONTACT_KEYS
from deliversim.interop import read_mot, write_coordinates_mot, write_grf_mot, write_opensim
from deliversim.model.skeleton import DOF_NAMES
from deliversim.motion.motion import Motion
from deliversim.tasks.lift import solve_lift
from deliversim.tasks.settings import LiftSettings


@pytest.fixture(scope="module")
def lift(skeleton):
    return solve_lift(skeleton, LiftSettings()).motion


def parse_plain(path):
    """(header lines before endheader, labels, rows as float arrays), independently of read_mot."""
    text = path.read_text().split("\n")
    end = text.index("endheader")
    labels = text[end + 1].split("\t")
    rows = np.array([[float(x) for x in ln.split("\t")] for ln in text[end + 2:] if ln])
    return text[:end], labels, rows


def test_coordinates_mot_header_units_and_values(lift, tmp_path):
    p = write_coordinates_mot(lift, tmp_path / "motion.mot")
    head, labels, rows = parse_plain(p)
    assert head[0] == "deliversim_coordinates"
    assert head[1:5] == ["version=1", f"nRows={len(lift.time)}", f"nColumns={1 + len(DOF_NAMES)}", "inDegrees=yes"]
    assert labels == ["time", *DOF_NAMES]
    assert rows.shape == (len(lift.time), 15)
    np.testing.assert_allclose(rows[:, 0], lift.time, rtol=0, atol=1e-12)
    for j, d in enumerate(DOF_NAMES):
        expect = lift.q[:, j] if d in ("global_y", "global_z") else np.degrees(lift.q[:, j])  # m, else degrees
        np.testing.assert_allclose(rows[:, 1 + j], expect, rtol=1e-13, atol=1e-12)
    # Units are what they say: the knee flexes tens of degrees in a lift from 30 cm.
    assert 20 < rows[:, 1 + DOF_NAMES.index("knee_r")].max() < 170
    header, labels2, data = read_mot(p)
    assert header["inDegrees"] == "yes" and labels2 == labels
    np.testing.assert_array_equal(data, rows)
    assert any("degrees" in c and "in m" in c for c in header["comments"])


def test_opensim_names_and_signs(lift, tmp_path):
    p = write_coordinates_mot(lift, tmp_path / "os.mot", names="opensim")
    _, labels, rows = parse_plain(p)
    col = {n: rows[:, i] for i, n in enumerate(labels)}
    q = {d: lift.q[:, j] for j, d in enumerate(DOF_NAMES)}
    deg = np.degrees
    np.testing.assert_allclose(col["hip_flexion_r"], -deg(q["hip_r"]), atol=1e-12)
    np.testing.assert_allclose(col["knee_angle_l"], -deg(q["knee_l"]), atol=1e-12)
    np.testing.assert_allclose(col["ankle_angle_r"], -deg(q["ankle_r"]), atol=1e-12)
    np.testing.assert_allclose(col["lumbar_extension"], -deg(q["spine"]), atol=1e-12)
    np.testing.assert_allclose(col["arm_flex_l"], col["arm_flex_r"], atol=0)  # one arm stands for both
    np.testing.assert_allclose(col["pelvis_tilt"], -deg(q["global_rot"]), atol=1e-12)
    # pelvis_ty is the pelvis height above the floor, from the Motion's own kinematics.
    np.testing.assert_allclose(col["pelvis_ty"], lift.points()["pelvis"][:, 1], atol=1e-9)
    np.testing.assert_allclose(col["pelvis_tx"], lift.points()["pelvis"][:, 0], atol=1e-9)
    # OpenSim's signs: hip flexion positive, knee flexion negative, in a squat lift.
    assert col["hip_flexion_r"].max() > 20 and col["knee_angle_r"].min() < -20


def test_grf_mot_frame_and_values(lift, tmp_path):
    p = write_grf_mot(lift, tmp_path / "grf.mot")
    head, labels, rows = parse_plain(p)
    assert head[1:5] == ["version=1", f"nRows={len(lift.time)}", "nColumns=19", "inDegrees=no"]
    assert any("x forward, y up, z right" in h for h in head)
    col = {n: rows[:, i] for i, n in enumerate(labels)}
    grf, cop = lift.grf(), lift.cop()
    for s in ("r", "l"):
        np.testing.assert_allclose(col[f"{s}_ground_force_vx"], grf[s][:, 0], atol=1e-9)  # our y (forward)
        np.testing.assert_allclose(col[f"{s}_ground_force_vy"], grf[s][:, 1], atol=1e-9)  # our z (up)
        assert np.all(col[f"{s}_ground_force_vz"] == 0) and np.all(col[f"{s}_ground_force_pz"] == 0)
        np.testing.assert_allclose(col[f"{s}_ground_force_px"], cop[s], atol=1e-9)
        assert np.all(col[f"{s}_ground_force_py"] == 0)
    # y is up in OpenSim: the floor pushes the standing feet up, with hundreds of newtons in all.
    assert np.all(col["r_ground_force_vy"] >= 0) and np.all(col["l_ground_force_vy"] >= 0)
    assert np.all(col["r_ground_force_vy"] + col["l_ground_force_vy"] > 0.5 * lift.skeleton.total_mass * 9.81)


def test_grf_point_and_torque_reproduce_the_contact_wrench(lift, tmp_path):
    """Sum over feet of p x F + T equals the sum over contact points of r x f, about the origin."""
    _, labels, rows = parse_plain(write_grf_mot(lift, tmp_path / "grf.mot"))
    col = {n: rows[:, i] for i, n in enumerate(labels)}
    pts = lift.points()
    exact = np.zeros(len(lift.time))  # moment about the lateral axis (OpenSim z = our x)
    for k, (s, name) in enumerate(CONTACT_KEYS):
        y, z = pts[f"{name}_{s}"][:, 0], pts[f"{name}_{s}"][:, 1]
        exact += y * lift.f_contact[:, 2 * k + 1] - z * lift.f_contact[:, 2 * k]
    files = np.zeros(len(lift.time))
    for s in ("r", "l"):
        px, py = col[f"{s}_ground_force_px"], col[f"{s}_ground_force_py"]
        fx, fy = col[f"{s}_ground_force_vx"], col[f"{s}_ground_force_vy"]
        files += px * fy - py * fx + col[f"{s}_ground_torque_z"]
    np.testing.assert_allclose(files, exact, rtol=1e-9, atol=1e-6)


def test_unloaded_foot_gets_zero_force_and_holds_its_last_point(lift, tmp_path):
    f = lift.f_contact.copy()
    left = [2 * k + c for k, (s, _) in enumerate(CONTACT_KEYS) if s == "l" for c in (0, 1)]
    f[8:14, left] = 0.0  # the left foot carries nothing for six samples
    m = Motion(lift.skeleton, lift.time, lift.q, lift.qd, lift.qdd, lift.tau, f, lift.box_mass, lift.phase)
    header, labels, rows = read_mot(write_grf_mot(m, tmp_path / "grf.mot"))
    col = {n: rows[:, i] for i, n in enumerate(labels)}
    assert np.all(col["l_ground_force_vy"][8:14] == 0) and np.all(col["l_ground_torque_z"][8:14] == 0)
    assert np.all(col["l_ground_force_px"][8:14] == col["l_ground_force_px"][7])
    assert np.isfinite(rows).all()
    assert header["nRows"] == str(len(lift.time))


def test_write_opensim_folder_and_external_loads(lift, tmp_path):
    paths = write_opensim(tmp_path / "opensim", lift)
    assert {p.name for p in paths.values()} == {"motion.mot", "motion_opensim_names.mot", "grf.mot",
                                                "external_loads.xml", "model.osim", "contact_loads.mot",
                                                "external_loads_contacts.xml"}
    root = ET.parse(paths["external_loads"]).getroot()
    forces = root.findall(".//ExternalForce")
    assert [f.get("name") for f in forces] == ["r_foot_grf", "l_foot_grf"]
    _, labels, _ = read_mot(paths["grf"])
    for f in forces:
        assert f.findtext("applied_to_body") in ("calcn_r", "calcn_l")
        for tag in ("force_identifier", "point_identifier", "torque_identifier"):
            ident = f.findtext(tag)
            assert all(ident + a in labels for a in "xyz")  # the identifiers name real columns
    assert root.findtext(".//datafile") == "grf.mot"


def test_read_mot_refuses_a_broken_file(tmp_path):
    p = tmp_path / "bad.mot"
    p.write_text("x\nversion=1\nnRows=3\nnColumns=2\nendheader\ntime\ta\n0\t1\n")
    with pytest.raises(ValueError, match="header says 3 x 2"):
        read_mot(p)
    p.write_text("x\nversion=1\n")
    with pytest.raises(ValueError, match="endheader"):
        read_mot(p)
