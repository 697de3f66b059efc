"""Colours and the stick-figure layout shared by figures, Rerun and video.

Colours come from the MuJoCo twin (``deliversim.model.mjcf.RGBA``): right limbs blue,
left limbs red, box brown. The trunk and arm, beige in MuJoCo, are drawn dark grey on
white paper.

A stick figure is a set of chains (polylines) over the named points of
``deliversim.dynamics`` (``Motion.points()``; the same names as the MJCF sites). In 3-D
each point sits at the lateral x of its side (``mjcf.LATERAL``: right leg +9 cm, left leg
-9 cm, arm +20 cm, trunk 0), exactly where the twin draws it, so a side view shows the
right limbs in front.
"""

from __future__ import annotations

import numpy as np

from deliversim.model.mjcf import BOX_SIZE, LATERAL, RGBA


def _rgb(text: str) -> tuple[float, float, float]:
    r, g, b = (float(v) for v in text.split()[:3])
    return (r, g, b)


RIGHT = _rgb(RGBA["r"])
LEFT = _rgb(RGBA["l"])
BODY = (0.25, 0.25, 0.25)
BOX = _rgb(RGBA["box"])
SIDE_COLOR = {"r": RIGHT, "l": LEFT}
HEAD_RADIUS = 0.10  # m, as drawn in the MJCF
BOX_EDGE = BOX_SIZE  # m, edge of the drawn box (the box is a point mass at the hand)

# chain name -> ((point name, lateral key), ...); lateral key indexes LATERAL (0 if absent)
CHAINS: dict[str, tuple[tuple[str, str], ...]] = {
    "leg_l": (("pelvis", "l"), ("knee_l", "l"), ("ankle_l", "l"), ("heel_l", "l"), ("ball_l", "l"),
              ("toe_l", "l")),
    "hips": (("pelvis", "l"), ("pelvis", "r")),
    "trunk": (("pelvis", "body"), ("shoulder", "body"), ("head", "body")),
    "leg_r": (("pelvis", "r"), ("knee_r", "r"), ("ankle_r", "r"), ("heel_r", "r"), ("ball_r", "r"),
              ("toe_r", "r")),
    "shoulders": (("shoulder", "body"), ("shoulder", "arm")),
    "arm": (("shoulder", "arm"), ("elbow", "arm"), ("hand", "arm")),
}
CHAIN_COLOR = {"leg_l": LEFT, "hips": BODY, "trunk": BODY, "leg_r": RIGHT, "shoulders": BODY, "arm": BODY}
# Chains drawn in the 2-D stick figure (the lateral bars vanish in a side view), back to front.
CHAINS_2D = ("leg_l", "trunk", "leg_r", "arm")
POINTS_NEEDED = tuple(sorted({p for c in CHAINS.values() for p, _ in c}))


def lateral(key: str) -> float:
    """Drawing offset along x (m) of a side key ('r', 'l', 'arm'; anything else 0)."""
    return float(LATERAL.get(key, 0.0))


def chain_polylines_3d(points: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Each chain's 3-D polyline per sample: name -> (N, k, 3) (m), x lateral, y forward, z up.

    points: name -> (N, 2) (y, z) in m, as from ``Motion.points()``.
    """
    out = {}
    for name, chain in CHAINS.items():
        n = len(points[chain[0][0]])
        arr = np.empty((n, len(chain), 3))
        for j, (p, key) in enumerate(chain):
            arr[:, j, 0] = lateral(key)
            arr[:, j, 1:] = points[p]
        out[name] = arr
    return out


def faded(color: tuple[float, float, float], a: float) -> tuple[float, float, float]:
    """color blended towards white: a = 1 the colour itself, a = 0 white."""
    return tuple(1.0 - a * (1.0 - c) for c in color)


def rgb255(c: tuple[float, float, float], alpha: float = 1.0) -> list[int]:
    """Colour in 0..1 floats -> [r, g, b, a] in 0..255 (Rerun's form)."""
    return [int(round(255 * v)) for v in (*c, alpha)]


# zlib level of the PNGs: 1 instead of Pillow's 6 encodes a figure faster for 11 % more
# bytes (docs/findings/performance.md).
PNG_COMPRESSION = 1


def save_png(fig, target, dpi: float | None = None) -> None:
    """fig as a PNG into target (a path or a binary file), at dpi (None: the figure's)."""
    kw = {} if dpi is None else {"dpi": dpi}
    fig.savefig(target, format="png", pil_kwargs={"compress_level": PNG_COMPRESSION}, **kw)
