"""Two-joint muscles in the effort: a moment at a muscle's second joint comes with its first.

A joint-torque effort charges the net moment of each joint separately, so a moment pair
that one two-joint muscle makes at once (the gastrocnemius' ankle plantarflexion with knee
flexion, the rectus femoris' knee extension with hip flexion, the hamstrings' hip
extension with knee flexion) costs as much as two muscles' work. People's gait leans on
exactly those pairs: the gastrocnemius flexes the knee in pre-swing while it pushes off,
the rectus femoris restrains the knee's flexion in early swing while the hip flexes, the
hamstrings brake hip and knee in terminal swing (Neptune, Kautz & Zajac 2001, J Biomech
34:1387; Riley & Kerrigan 1998, Arch Phys Med Rehabil 79:1394; Winter 1991). Here each leg
gets the three as actuators of one direction each (pulling only): a muscle's moment u at
its first joint (N m, >= 0, at most its share of that joint's strength) adds ratio x u at
its second, and the effort charges (u / range of the first joint)^2 for it, as the
mono-articular remainder at each joint is charged (its net active moment less the muscles'
share, over its range). The moment-arm ratios are of the order of those of the lower-limb
model of Arnold et al. 2010 (Ann Biomed Eng 38:269) over the gait's ranges; the shares of
strength are their muscles' shares of the groups' cross-sectional areas (Ward et al. 2009,
Clin Orthop Relat Res 467:1074). docs/findings/carrying.md, "Two-joint muscles".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deliversim.model.skeleton import DOF_NAMES


@dataclass(frozen=True)
class TwoJointMuscle:
    """One leg's two-joint muscle: sign x u (N m) at joint `first`, sign_second x ratio x u
    at `second` (this model's generalised-force signs, DESIGN.md), u in [0, share x the
    first joint's strength in that direction]."""

    name: str
    first: str
    second: str
    sign: float
    sign_second: float
    ratio: float
    share: float


# Hip: + extends; knee: + flexes; ankle: + plantarflexes (the torques' signs of DESIGN.md).
MUSCLES = (
    # The gastrocnemius: Achilles moment arm ~5 cm at the ankle, ~2 cm at the knee; about
    # 0.38 of the triceps surae's cross-section (the soleus the rest).
    TwoJointMuscle("gastrocnemius", "ankle", "knee", +1.0, +1.0, 0.4, 0.38),
    # The rectus femoris: ~4.5 cm at the knee (over the patella), ~4 cm at the hip; about
    # 0.22 of the quadriceps' cross-section.
    TwoJointMuscle("rectus_femoris", "knee", "hip", -1.0, -1.0, 0.9, 0.22),
    # The hamstrings: ~6 cm at the hip, ~3 cm at the knee; about half of the hip
    # extensors' strength (the gluteus maximus and adductor magnus the rest).
    TwoJointMuscle("hamstrings", "hip", "knee", +1.0, +1.0, 0.5, 0.5),
)
SIDES = ("r", "l")
N_MUSCLES = len(MUSCLES) * len(SIDES)  # columns of the activations, right leg's first


def moment_matrix(n_dof: int = len(DOF_NAMES)) -> np.ndarray:
    """(N_MUSCLES, n_dof) generalised force per unit of each muscle's first-joint moment u."""
    R = np.zeros((N_MUSCLES, n_dof))
    for k, (side, m) in enumerate((s, m) for s in SIDES for m in MUSCLES):
        R[k, DOF_NAMES.index(f"{m.first}_{side}")] = m.sign
        R[k, DOF_NAMES.index(f"{m.second}_{side}")] = m.sign_second * m.ratio
    return R


def first_joints() -> list[int]:
    """(N_MUSCLES,) the DOF index of each muscle column's first joint."""
    return [DOF_NAMES.index(f"{m.first}_{s}") for s in SIDES for m in MUSCLES]


def upper_bounds(tau_lower: np.ndarray, tau_upper: np.ndarray) -> np.ndarray:
    """(N_MUSCLES,) the largest first-joint moment u (N m) of each column: its share of the
    first joint's strength in the muscle's direction (tau_lower, tau_upper (14,) N m)."""
    out = []
    for s in SIDES:
        for m in MUSCLES:
            j = DOF_NAMES.index(f"{m.first}_{s}")
            out.append(m.share * (tau_upper[j] if m.sign > 0 else -tau_lower[j]))
    return np.array(out)
