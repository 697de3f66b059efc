"""An OpenSim model (.osim) of the skeleton and per-contact-point external loads.

The model is written as OpenSim 4 XML text (no ``opensim`` package needed to write it)
from the MuJoCo twin that ``deliversim.model.mjcf`` builds from the same data file:
bodies (mass, centre of mass, principal inertia), joints at the body origins, the box as a
body welded to the forearm at the hand (its mass the motion's box mass).

Frames: OpenSim's ground is x forward, y up, z to the right; ours is x to the right,
y forward, z up, so OpenSim (x, y, z) = (our y, our z, our x). Our joint axes are -x, i.e.
OpenSim's -z: every hinge is a CustomJoint rotating about +z by minus our coordinate, so
coordinate values, names (``DOF_NAMES``, ``motion.mot``) and generalised forces keep our
signs. The pelvis
joint carries global_y (translation along x), global_z (along y, about the standing pelvis
height) and global_rot; the feet are named calcn_r / calcn_l (as in gait2392, so
external_loads.xml applies to them) and the toes toes_r / toes_l.

Contact loads (``contact_loads.mot``, ``external_loads_contacts.xml``): one force per
contact point (heel, ball, toe per foot), applied at the point (OpenSim ground frame) to
the body that carries it in our model, so the toes' share reaches the toes (the per-foot
grf.mot applies a whole foot to calcn).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from deliversim.dynamics.functions import CONTACT_KEYS
from deliversim.interop.storage import write_mot
from deliversim.model.mjcf import load_model
from deliversim.motion.motion import Motion

OSIM_BODY = {"foot_r": "calcn_r", "foot_l": "calcn_l"}  # our body -> OpenSim name (others kept)
GROUND = "ground"


def _os(v) -> str:
    """Our vector (x, y, z) in OpenSim axes, as text."""
    x, y, z = (float(a) for a in v)
    return f"{y:.12g} {z:.12g} {x:.12g}"


def _axis(name: str, coord: str | None, axis: str, sign: int = 1) -> str:
    fn = (f'<LinearFunction name="function"><coefficients>{sign} 0</coefficients></LinearFunction>'
          if coord else "")
    return (f'<TransformAxis name="{name}"><coordinates>{coord or ""}</coordinates><axis>{axis}</axis>{fn}'
            "</TransformAxis>")


def _frame(name: str, parent: str, translation: str) -> str:
    return (f'<PhysicalOffsetFrame name="{name}"><socket_parent>{parent}</socket_parent>'
            f"<translation>{translation}</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame>")


def _coordinate(name: str, rotational: bool) -> str:
    rng = "-6.2832 6.2832" if rotational else "-100 100"
    return (f'<Coordinate name="{name}"><default_value>0</default_value><range>{rng}</range>'
            "<clamped>false</clamped><locked>false</locked></Coordinate>")


def osim_text(motion: Motion) -> str:
    """The .osim XML of the motion's skeleton with its (constant) box mass (module docstring)."""
    box_mass = np.unique(motion.box_mass)
    if len(box_mass) != 1:
        raise ValueError("the .osim model holds one box mass; this motion changes it "
                         f"({box_mass.min():g} to {box_mass.max():g} kg)")
    m = load_model(motion.skeleton)
    m.body_mass[m.body("box").id] = float(box_mass[0])
    names = {b: OSIM_BODY.get(m.body(b).name, m.body(b).name) for b in range(1, m.nbody)}
    path = {b: f"/bodyset/{names[b]}" for b in names}
    path[0] = f"/{GROUND}"
    bodies, joints = [], []
    for b in range(1, m.nbody):
        if m.body_mass[b] <= 0:
            continue
        I = m.body_inertia[b]  # principal axes = body axes (body_iquat is identity here)
        bodies.append(f'<Body name="{names[b]}"><mass>{m.body_mass[b]:.12g}</mass>'
                      f"<mass_center>{_os(m.body_ipos[b])}</mass_center>"
                      f"<inertia>{I[1]:.12g} {I[2]:.12g} {I[0]:.12g} 0 0 0</inertia></Body>")
        parent = int(m.body_parentid[b])
        pname = GROUND if parent == 0 else names[parent]
        frames = _frame(f"{pname}_offset_{names[b]}", path[parent], _os(m.body_pos[b])) + _frame(
            f"{names[b]}_offset", path[b], "0 0 0")
        jnts = [j for j in range(m.njnt) if m.jnt_bodyid[j] == b]
        sockets = (f"<socket_parent_frame>{pname}_offset_{names[b]}</socket_parent_frame>"
                   f"<socket_child_frame>{names[b]}_offset</socket_child_frame>")
        if not jnts:
            joints.append(f'<WeldJoint name="{names[b]}_weld">{sockets}<frames>{frames}</frames></WeldJoint>')
            continue
        hinge = [m.joint(j).name for j in jnts if m.jnt_type[j] == 3]
        slide = {tuple(np.round(m.jnt_axis[j]).astype(int)): m.joint(j).name for j in jnts if m.jnt_type[j] == 2}
        coords = "".join(_coordinate(m.joint(j).name, m.jnt_type[j] == 3) for j in jnts)
        st = "".join([
            _axis("rotation1", None, "1 0 0"), _axis("rotation2", None, "0 1 0"),
            _axis("rotation3", hinge[0] if hinge else None, "0 0 1", -1),
            _axis("translation1", slide.get((0, 1, 0)), "1 0 0"),
            _axis("translation2", slide.get((0, 0, 1)), "0 1 0"),
            _axis("translation3", None, "0 0 1"),
        ])
        joints.append(f'<CustomJoint name="{names[b]}_joint">{sockets}<coordinates>{coords}</coordinates>'
                      f"<frames>{frames}</frames><SpatialTransform>{st}</SpatialTransform></CustomJoint>")
    g = m.opt.gravity
    return ('<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40000">\n'
            f'<Model name="deliversim_skeleton">\n<credits>deliversim, from {motion.skeleton.source}</credits>\n'
            f'<Ground name="{GROUND}"/>\n<gravity>{_os(g)}</gravity>\n'
            '<BodySet name="bodyset"><objects>\n' + "\n".join(bodies) + "\n</objects></BodySet>\n"
            '<JointSet name="jointset"><objects>\n' + "\n".join(joints) + "\n</objects></JointSet>\n"
            "</Model>\n</OpenSimDocument>\n")


def contact_body_names(motion: Motion) -> list[str]:
    """OpenSim body carrying each contact point (CONTACT_KEYS order)."""
    m = load_model(motion.skeleton)
    bodies = [m.site_bodyid[m.site(f"{n}_{s}").id] for s, n in CONTACT_KEYS]
    return [OSIM_BODY.get(m.body(int(b)).name, m.body(int(b)).name) for b in bodies]


def contact_loads_table(motion: Motion) -> tuple[list[str], np.ndarray]:
    """(labels, data (N, 1 + 6 x 9)): per contact point force (N), point (m), torque 0,
    in OpenSim's ground frame; columns ``<point>_force_v{x,y,z}``, ``_p{x,y,z}``, ``_torque_{x,y,z}``."""
    pts = motion.points()
    labels, cols = ["time"], [motion.time]
    zero = np.zeros(len(motion.time))
    for k, (side, name) in enumerate(CONTACT_KEYS):
        key = f"{name}_{side}"
        p = pts[key]
        fy, fz = motion.f_contact[:, 2 * k], motion.f_contact[:, 2 * k + 1]
        labels += [f"{key}_force_v{a}" for a in "xyz"] + [f"{key}_force_p{a}" for a in "xyz"]
        labels += [f"{key}_torque_{a}" for a in "xyz"]
        cols += [fy, fz, zero, p[:, 0], p[:, 1], zero, zero, zero, zero]
    return labels, np.column_stack(cols)


def contact_loads_xml(motion: Motion, datafile: str) -> str:
    """ExternalLoads XML applying contact_loads.mot's points to their bodies."""
    forces = []
    for (side, name), body in zip(CONTACT_KEYS, contact_body_names(motion), strict=True):
        key = f"{name}_{side}"
        forces.append(
            f'<ExternalForce name="{key}"><applied_to_body>{body}</applied_to_body>'
            "<force_expressed_in_body>ground</force_expressed_in_body>"
            "<point_expressed_in_body>ground</point_expressed_in_body>"
            f"<force_identifier>{key}_force_v</force_identifier><point_identifier>{key}_force_p</point_identifier>"
            f"<torque_identifier>{key}_torque_</torque_identifier>"
            f"<data_source_name>{datafile}</data_source_name></ExternalForce>")
    return ('<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40000">\n'
            '<ExternalLoads name="deliversim_contact_loads"><objects>\n' + "\n".join(forces)
            + f"\n</objects><datafile>{datafile}</datafile></ExternalLoads>\n</OpenSimDocument>\n")


def write_osim(out_dir: str | Path, motion: Motion) -> dict[str, Path]:
    """Write model.osim, contact_loads.mot and external_loads_contacts.xml into out_dir."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    model = out / "model.osim"
    model.write_text(osim_text(motion))
    labels, data = contact_loads_table(motion)
    loads = write_mot(out / "contact_loads.mot", "deliversim_contact_loads", labels, data, False,
                      ("# deliversim contact forces per point in OpenSim's ground frame (x forward, y up); N, m",))
    xml = out / "external_loads_contacts.xml"
    xml.write_text(contact_loads_xml(motion, loads.name))
    return {"model": model, "contact_loads": loads, "external_loads_contacts": xml}
