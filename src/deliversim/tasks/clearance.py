"""How far the box (at the hand) keeps from the body: shared by the task problems
(tasks.contact) and the reachability check of the inputs (tasks.settings)."""

from __future__ import annotations

from deliversim.model.mjcf import BOX_SIZE, LIMB_RADIUS

# Body points the box must keep away from: the clearance is half the box edge plus the
# radius of the segment drawn there (the MJCF's capsules), so the drawn box never
# overlaps the drawn body. Source: model.
_CLEARANCE_SEGMENT = {
    "pelvis": "pelvis",
    "com_trunk": "trunk",
    "com_thigh_r": "thigh",
    "com_thigh_l": "thigh",
    "knee_r": "shank",
    "knee_l": "shank",
    "com_shank_r": "shank",
    "com_shank_l": "shank",
}
BOX_CLEARANCE = {p: BOX_SIZE / 2 + LIMB_RADIUS[seg] for p, seg in _CLEARANCE_SEGMENT.items()}  # m, by point
