"""The sampled result of a prediction: one phase (a Motion) or a whole delivery.

Shapes: N samples; q, qd, qdd, tau (N, 14) in DOF order (rad, rad/s, rad/s^2, N m; m and N
for the global translations); f_contact (N, 12) as documented in
``deliversim.dynamics.functions`` (N); time (N,) in s; phase (N,) phase names.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from deliversim.dynamics.functions import CONTACT_KEYS, dynamics_functions
from deliversim.dynamics.numeric import point_kinematics
from deliversim.model.skeleton import SIDES, Skeleton


@dataclass(frozen=True)
class Motion:
    """Sampled joint trajectories, torques and contact forces of one or more phases.

    box_mass is the point mass at the hand (kg), one value per sample (N,) so a phase that
    puts the box down can drop it. info holds per-phase solver facts (for summary.json).
    """

    skeleton: Skeleton
    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    f_contact: np.ndarray
    box_mass: np.ndarray
    phase: np.ndarray
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.time)
        for name in ("q", "qd", "qdd", "tau"):
            if getattr(self, name).shape != (n, 14):
                raise ValueError(f"Motion.{name} must have shape ({n}, 14), got {getattr(self, name).shape}")
        if self.f_contact.shape != (n, 12):
            raise ValueError(f"Motion.f_contact must have shape ({n}, 12), got {self.f_contact.shape}")

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0])

    @property
    def phases(self) -> list[str]:
        """Phase names in order of appearance."""
        seen: list[str] = []
        for p in self.phase:
            if not seen or seen[-1] != p:
                seen.append(str(p))
        return seen

    def phase_slice(self, name: str) -> slice:
        idx = np.flatnonzero(self.phase == name)
        return slice(int(idx[0]), int(idx[-1]) + 1)

    def points(self) -> dict[str, np.ndarray]:
        """Named point positions, each (N, 2) (m), from deliversim.dynamics.point_kinematics.

        Kept for the q, box masses and skeleton they were computed from (a run folder's
        writing asks for them six times: 0.07 s each for a delivery); copies are returned."""
        key = (id(self.skeleton), hash(self.q.tobytes()), hash(self.box_mass.tobytes()))
        cached = self.__dict__.get("_points")
        if cached is None or cached[0] != key:
            cached = (key, self._compute_points())
            object.__setattr__(self, "_points", cached)  # frozen: the cache is not a field
        return {n: v.copy() for n, v in cached[1].items()}

    def _compute_points(self) -> dict[str, np.ndarray]:
        fns = dynamics_functions(self.skeleton)
        pos = np.empty((len(self.time), len(fns.point_names), 2))
        for m in np.unique(self.box_mass):
            sel = self.box_mass == m
            pos[sel] = point_kinematics(self.skeleton, self.q[sel], box_mass=float(m))[0]
        return {n: pos[:, i] for i, n in enumerate(fns.point_names)}

    def grf(self) -> dict[str, np.ndarray]:
        """Per-foot ground reaction force {'r': (N, 2), 'l': (N, 2)} (y, z in N)."""
        out = {}
        for s in SIDES:
            cols = [k for k, key in enumerate(CONTACT_KEYS) if key[0] == s]
            out[s] = sum(self.f_contact[:, 2 * k : 2 * k + 2] for k in cols)
        return out

    def cop(self, min_force: float = 1.0) -> dict[str, np.ndarray]:
        """Per-foot centre of pressure y (m), (N,), NaN where the foot carries < min_force N."""
        pts = self.points()
        out = {}
        for s in SIDES:
            num = np.zeros(len(self.time))
            den = np.zeros(len(self.time))
            for k, (side, name) in enumerate(CONTACT_KEYS):
                if side == s:
                    fz = self.f_contact[:, 2 * k + 1]
                    num += fz * pts[f"{name}_{s}"][:, 0]
                    den += fz
            with np.errstate(invalid="ignore", divide="ignore"):
                out[s] = np.where(den >= min_force, num / den, np.nan)
        return out

    def box_position(self) -> np.ndarray:
        """Box (hand) position (N, 2) (m)."""
        return self.points()["hand"]

    def peak_torques(self) -> dict[str, float]:
        """Largest |tau| per DOF over the motion (N m or N)."""
        from deliversim.model.skeleton import DOF_NAMES

        return {n: float(np.max(np.abs(self.tau[:, i]))) for i, n in enumerate(DOF_NAMES)}


def concatenate(motions: list[Motion]) -> Motion:
    """Join phases end to end; each next phase's first sample (equal to the previous
    phase's last) is dropped, and times are shifted to run on."""
    parts = {k: [] for k in ("time", "q", "qd", "qdd", "tau", "f_contact", "box_mass", "phase")}
    t0 = 0.0
    info = {}
    for i, m in enumerate(motions):
        sl = slice(0, None) if i == 0 else slice(1, None)
        parts["time"].append(m.time[sl] - m.time[0] + t0)
        for k in ("q", "qd", "qdd", "tau", "f_contact", "box_mass", "phase"):
            parts[k].append(getattr(m, k)[sl])
        t0 = parts["time"][-1][-1]
        info.update(m.info)
    return Motion(motions[0].skeleton, **{k: np.concatenate(v) for k, v in parts.items()}, info=info)
