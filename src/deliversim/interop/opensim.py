"""OpenSim files of a Motion: coordinates (.mot), ground reaction forces (external-loads
.mot) and the ExternalLoads XML that applies them (Storage format: ``interop.storage``).

motion.mot: the 14 coordinates (deg; global_y, global_z in m), our DOF names or, with
names='opensim', gait2392 / Rajagopal names, signs and offsets (``OPENSIM_COORDINATES``).
grf.mot: per foot, force (N), centre of pressure (m) and free torque (N m) in OpenSim's
ground frame (x forward, y up, z right). Conventions, the name table and the round trip
through OpenSim's InverseDynamicsTool: docs/findings/opensim.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from deliversim.dynamics.functions import CONTACT_KEYS
from deliversim.interop.storage import write_mot
from deliversim.model.skeleton import DOF_NAMES, SIDES
from deliversim.motion.motion import Motion

MIN_FORCE = 1.0  # N, as Motion.cop
TRANSLATIONS = ("global_y", "global_z")
# deliversim DOF -> [(OpenSim name, sign, offset)], value = sign * q + offset (deg or m);
# offset None: the standing pelvis height, thigh + shank length of the skeleton.
OPENSIM_COORDINATES: dict[str, list[tuple[str, float, float | None]]] = {
    "global_y": [("pelvis_tx", 1.0, 0.0)],
    "global_z": [("pelvis_ty", 1.0, None)],
    "global_rot": [("pelvis_tilt", -1.0, 0.0)],
    "spine": [("lumbar_extension", -1.0, 0.0)],
    "shoulder": [("arm_flex_r", -1.0, 0.0), ("arm_flex_l", -1.0, 0.0)],
    "elbow": [("elbow_flex_r", -1.0, 0.0), ("elbow_flex_l", -1.0, 0.0)],
    **{f"{j}_{s}": [(f"{o}_{s}", -1.0, 0.0)] for s in SIDES for j, o in
       (("hip", "hip_flexion"), ("knee", "knee_angle"), ("ankle", "ankle_angle"), ("mtp", "mtp_angle"))},
}
GRF_SUFFIXES = ("ground_force_vx", "ground_force_vy", "ground_force_vz", "ground_force_px", "ground_force_py",
                "ground_force_pz", "ground_torque_x", "ground_torque_y", "ground_torque_z")
FOOT_BODY = {"r": "calcn_r", "l": "calcn_l"}  # OpenSim body names the loads apply to


def coordinate_table(motion: Motion, names: str = "deliversim") -> tuple[list[str], np.ndarray]:
    """(labels, data (N, 1 + n)) of the coordinates: degrees for rotations, m for translations."""
    if names not in ("deliversim", "opensim"):
        raise ValueError(f"names must be 'deliversim' or 'opensim', got {names!r}")
    labels, cols = ["time"], [motion.time]
    standing = motion.skeleton.lengths["thigh"] + motion.skeleton.lengths["shank"]
    for j, d in enumerate(DOF_NAMES):
        v = motion.q[:, j] if d in TRANSLATIONS else np.degrees(motion.q[:, j])
        if names == "deliversim":
            labels.append(d)
            cols.append(v)
        else:
            for o, sign, offset in OPENSIM_COORDINATES[d]:
                labels.append(o)
                cols.append(sign * v + (standing if offset is None else offset))
    return labels, np.column_stack(cols)


def write_coordinates_mot(motion: Motion, path: str | Path, names: str = "deliversim") -> Path:
    """The joint angles as an OpenSim coordinates file (see the module docstring)."""
    labels, data = coordinate_table(motion, names)
    comments = (
        "# deliversim joint coordinates: rotations in degrees, translations (global_y/pelvis_tx, "
        "global_z/pelvis_ty) in m",
        f"# column names: {names} (mapping and signs: deliversim.interop.opensim)",
    )
    return write_mot(path, "deliversim_coordinates", labels, data, True, comments)


def _fill_points(p: np.ndarray, present: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """CoP y where the foot is loaded; elsewhere the last one (the next one before the first)."""
    if not present.any():
        return fallback.copy()
    idx = np.where(present, np.arange(len(p)), -1)
    idx = np.maximum.accumulate(idx)
    idx[idx < 0] = np.flatnonzero(present)[0]
    return p[idx]


def grf_table(motion: Motion) -> tuple[list[str], np.ndarray]:
    """(labels, data (N, 1 + 18)) of the per-foot OpenSim external loads (module docstring)."""
    pts = motion.points()
    cop = motion.cop(MIN_FORCE)
    grf = motion.grf()
    labels, cols = ["time"], [motion.time]
    n = len(motion.time)
    for s in SIDES:
        loaded = ~np.isnan(cop[s])
        py = _fill_points(np.nan_to_num(cop[s]), loaded, pts[f"ball_{s}"][:, 0])
        torque = np.zeros(n)  # about the lateral axis (OpenSim z = our x): sum (y - py) fz - z fy
        for k, (side, name) in enumerate(CONTACT_KEYS):
            if side == s:
                y, z = pts[f"{name}_{s}"][:, 0], pts[f"{name}_{s}"][:, 1]
                fy, fz = motion.f_contact[:, 2 * k], motion.f_contact[:, 2 * k + 1]
                torque += (y - py) * fz - z * fy
        f = np.where(loaded[:, None], grf[s], 0.0)
        torque = np.where(loaded, torque, 0.0)
        zero = np.zeros(n)
        block = (f[:, 0], f[:, 1], zero, py, zero, zero, zero, zero, torque)
        labels += [f"{s}_{x}" for x in GRF_SUFFIXES]
        cols += list(block)
    return labels, np.column_stack(cols)


def write_grf_mot(motion: Motion, path: str | Path) -> Path:
    """The ground reaction forces as an OpenSim external-loads file (module docstring)."""
    labels, data = grf_table(motion)
    comments = (
        "# deliversim ground reaction forces in OpenSim's ground frame: x forward, y up, z right "
        "(deliversim: y forward, z up; OpenSim x is our y, OpenSim y our z)",
        "# forces in N, points (centre of pressure, on the floor) in m, torques about the point in N m",
        f"# a foot carrying < {MIN_FORCE:g} N: force 0, point held at its last centre of pressure",
    )
    return write_mot(path, "deliversim_grf", labels, data, False, comments)


def write_external_loads_xml(path: str | Path, datafile: str) -> Path:
    """An OpenSim ExternalLoads file applying grf.mot's two feet to calcn_r and calcn_l."""
    forces = []
    for s in SIDES:
        forces.append(
            f'      <ExternalForce name="{s}_foot_grf">\n'
            f"        <applied_to_body>{FOOT_BODY[s]}</applied_to_body>\n"
            "        <force_expressed_in_body>ground</force_expressed_in_body>\n"
            "        <point_expressed_in_body>ground</point_expressed_in_body>\n"
            f"        <force_identifier>{s}_ground_force_v</force_identifier>\n"
            f"        <point_identifier>{s}_ground_force_p</point_identifier>\n"
            f"        <torque_identifier>{s}_ground_torque_</torque_identifier>\n"
            f"        <data_source_name>{datafile}</data_source_name>\n"
            "      </ExternalForce>"
        )
    text = ('<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40000">\n'
            '  <ExternalLoads name="deliversim_external_loads">\n    <objects>\n'
            + "\n".join(forces)
            + f"\n    </objects>\n    <datafile>{datafile}</datafile>\n  </ExternalLoads>\n</OpenSimDocument>\n")
    path = Path(path)
    path.write_text(text)
    return path


def write_opensim(out_dir: str | Path, motion: Motion) -> dict[str, Path]:
    """Write motion.mot (our DOF names), motion_opensim_names.mot, grf.mot,
    external_loads.xml and (for a constant box mass) model.osim, contact_loads.mot and
    external_loads_contacts.xml into out_dir; returns {kind: path}."""
    from deliversim.interop.osim_model import write_osim

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    model = write_osim(out, motion) if len(np.unique(motion.box_mass)) == 1 else {}
    return {**model,
        "coordinates": write_coordinates_mot(motion, out / "motion.mot"),
        "coordinates_opensim_names": write_coordinates_mot(motion, out / "motion_opensim_names.mot", "opensim"),
        "grf": write_grf_mot(motion, out / "grf.mot"),
        "external_loads": write_external_loads_xml(out / "external_loads.xml", "grf.mot"),
    }
