"""The MuJoCo twin of a Skeleton, as the replays use it.

The model is generated in memory by ``deliversim.model.mjcf.load_model`` from the
motion's own skeleton (the checked-in ``mjcf/`` files are the same text: a test of the
model package proves they are current), so a replay never mixes a prediction with
another body.

MuJoCo's qpos, qvel, qacc and qfrc map 1:1 onto deliversim's q, qd, qdd, tau (DOF order
of ``deliversim.model.skeleton.DOF_NAMES``); the 11 motors are named after their joints.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from deliversim.dynamics.functions import CONTACT_KEYS
from deliversim.model.mjcf import load_model
from deliversim.model.skeleton import ACTUATED_DOFS, DOF_NAMES, SIDES, Skeleton


@dataclass(frozen=True)
class TwinIds:
    """Indices into one MjModel (all plain ints / int arrays).

    contact_site (12,): site of each contact point, CONTACT_KEYS order.
    contact_body (12,): body carrying that site.
    contact_geom (12,): collision sphere of that point.
    geom_foot: geom id -> foot index (0 = 'r', 1 = 'l') for the foot spheres.
    heel_site, toe_site (2,): per foot (SIDES order), the ends of its support span.
    """

    box: int
    pelvis_site: int
    head_site: int
    contact_site: np.ndarray
    contact_body: np.ndarray
    contact_geom: np.ndarray
    geom_foot: dict
    heel_site: np.ndarray
    toe_site: np.ndarray
    actuator_dof: np.ndarray


def load_twin(skel: Skeleton) -> tuple[mujoco.MjModel, TwinIds]:
    """Compile scene.xml + skeleton.xml for ``skel``; return the model and its indices."""
    m = load_model(skel)
    names = [m.joint(i).name for i in range(m.njnt)]
    if tuple(names) != DOF_NAMES or m.nv != len(DOF_NAMES):
        raise RuntimeError(f"MJCF joints {names} differ from DOF_NAMES {DOF_NAMES}")
    sites = [f"{n}_{s}" for s, n in CONTACT_KEYS]
    contact_site = np.array([m.site(n).id for n in sites])
    contact_geom = np.array([m.geom(n).id for n in sites])
    geom_foot = {int(g): SIDES.index(s) for g, (s, _) in zip(contact_geom, CONTACT_KEYS, strict=True)}
    act_dof = np.array([m.jnt_dofadr[m.actuator_trnid[a, 0]] for a in range(m.nu)])
    if tuple(act_dof) != ACTUATED_DOFS:
        raise RuntimeError(f"MJCF motors drive DOFs {act_dof}, expected {ACTUATED_DOFS}")
    ids = TwinIds(
        box=m.body("box").id,
        pelvis_site=m.site("pelvis").id,
        head_site=m.site("head").id,
        contact_site=contact_site,
        contact_body=m.site_bodyid[contact_site].copy(),
        contact_geom=contact_geom,
        geom_foot=geom_foot,
        heel_site=np.array([m.site(f"heel_{s}").id for s in SIDES]),
        toe_site=np.array([m.site(f"toe_{s}").id for s in SIDES]),
        actuator_dof=act_dof,
    )
    return m, ids


def set_box_mass(m: mujoco.MjModel, ids: TwinIds, mass: float) -> None:
    """Set the point mass at the hand (kg), keeping body_subtreemass consistent."""
    delta = float(mass) - float(m.body_mass[ids.box])
    if delta == 0.0:
        return
    m.body_mass[ids.box] = float(mass)
    b = ids.box
    while b > 0:
        m.body_subtreemass[b] += delta
        b = m.body_parentid[b]
    m.body_subtreemass[0] += delta


def actuated_names() -> list[str]:
    """Names of the 11 actuated joints (= motor names), in DOF order."""
    return [DOF_NAMES[i] for i in ACTUATED_DOFS]
