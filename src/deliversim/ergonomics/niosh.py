"""The revised NIOSH lifting equation: recommended weight limit (RWL) and lifting index (LI).

    RWL = LC * HM * VM * DM * AM * FM * CM,    LI = load weight / RWL

Source: Waters, Putz-Anderson, Garg & Fine (1993), Ergonomics 36(7):749-776, and the
Applications Manual, DHHS (NIOSH) Publication No. 94-110 (1994, revised 9/2021): section
1.3 (p. 7), Table 5 (FM, p. 15), Table 7 (CM, p. 18). Metric form (cm, kg) by default,
``units='us'`` (in, lb) for the manual's worked examples. H: hands from the midpoint
between the ankles; V: hand height; D: vertical travel; A: asymmetry angle (deg). The RWL
is evaluated at the origin, and also at the destination when the task needs significant
control there (the lower governs). Defaults, an occasional lift: 0.2 lifts/min, short work
duration, good coupling (FM = CM = 1).

The factors' formulas and bounds, and which V each table uses: docs/ergonomics.md.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

# Table 5 (manual p. 15): FM by frequency (lifts/min) and duration category, for V below
# and at/above 75 cm (30 in). Rows: F = 0.2, 0.5, 1, 2, ..., 15; above 15 lifts/min FM = 0.
FM_FREQUENCIES = (0.2, 0.5, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15)
FM_TABLE = {
    ("short", "low"): (1.00, .97, .94, .91, .88, .84, .80, .75, .70, .60, .52, .45, .41, .37, .00, .00, .00),
    ("short", "high"): (1.00, .97, .94, .91, .88, .84, .80, .75, .70, .60, .52, .45, .41, .37, .34, .31, .28),
    ("moderate", "low"): (.95, .92, .88, .84, .79, .72, .60, .50, .42, .35, .30, .26, .00, .00, .00, .00, .00),
    ("moderate", "high"): (.95, .92, .88, .84, .79, .72, .60, .50, .42, .35, .30, .26, .23, .21, .00, .00, .00),
    ("long", "low"): (.85, .81, .75, .65, .55, .45, .35, .27, .22, .18, .00, .00, .00, .00, .00, .00, .00),
    ("long", "high"): (.85, .81, .75, .65, .55, .45, .35, .27, .22, .18, .15, .13, .00, .00, .00, .00, .00),
}
WORK_DURATIONS = {"short": "<= 1 h", "moderate": "1-2 h", "long": "2-8 h"}
# Table 7 (manual p. 18): CM by coupling for V below / at or above 75 cm (30 in).
CM_TABLE = {"good": (1.00, 1.00), "fair": (0.95, 1.00), "poor": (0.90, 0.90)}


@dataclass(frozen=True)
class Units:
    """Constants of one unit system of the equation (lengths in cm or in, weights in kg or lb)."""

    length: str
    weight: str
    lc: float  # load constant
    h_min: float  # H below this is set to it (HM = 1)
    h_max: float  # HM = 0 beyond
    v_opt: float  # VM optimum height
    v_slope: float
    v_max: float  # VM = 0 beyond (upper limit of vertical reach)
    d_min: float  # D below this is set to it
    d_max: float  # DM = 0 beyond
    d_coef: float


UNITS = {
    "metric": Units("cm", "kg", 23.0, 25.0, 63.0, 75.0, 0.003, 175.0, 25.0, 175.0, 4.5),
    "us": Units("in", "lb", 51.0, 10.0, 25.0, 30.0, 0.0075, 70.0, 10.0, 70.0, 1.8),
}


@dataclass(frozen=True)
class NioshTask:
    """The task facts the motion does not give: how often, how long, what grip, what twist.

    frequency: lifts per minute (F < 0.2 is set to 0.2, manual p. 14); work_duration:
    'short' (<= 1 h), 'moderate' (1-2 h) or 'long' (2-8 h); coupling: 'good', 'fair' or
    'poor' (Table 6); asymmetry_deg: angle A (deg); significant_control: the load must be
    placed with care at the destination, so the RWL there counts too.
    """

    frequency: float = 0.2
    work_duration: str = "short"
    coupling: str = "good"
    asymmetry_deg: float = 0.0
    significant_control: bool = False

    def __post_init__(self):
        if self.work_duration not in WORK_DURATIONS:
            raise ValueError(f"work_duration {self.work_duration!r}: allowed {', '.join(WORK_DURATIONS)}")
        if self.coupling not in CM_TABLE:
            raise ValueError(f"coupling {self.coupling!r}: allowed {', '.join(CM_TABLE)}")
        if not (self.frequency >= 0 and self.asymmetry_deg >= 0):
            raise ValueError("frequency and asymmetry_deg must be >= 0")

    def as_dict(self) -> dict:
        return asdict(self)


def frequency_multiplier(frequency: float, work_duration: str, v: float, units: str = "metric") -> float:
    """FM from Table 5, linear in F between the two nearest rows (manual p. 7); 0 above 15/min."""
    band = "high" if v >= UNITS[units].v_opt else "low"
    f = max(float(frequency), FM_FREQUENCIES[0])
    if f > FM_FREQUENCIES[-1]:
        return 0.0
    return float(np.interp(f, FM_FREQUENCIES, FM_TABLE[(work_duration, band)]))


def coupling_multiplier(coupling: str, v: float, units: str = "metric") -> float:
    """CM from Table 7."""
    return CM_TABLE[coupling][int(v >= UNITS[units].v_opt)]


def multipliers(h: float, v: float, d: float, a: float = 0.0, units: str = "metric") -> dict[str, float]:
    """HM, VM, DM, AM (dimensionless) from H, V, D (cm or in) and A (deg), with the
    manual's limits applied (H and D raised to their minimum; zero beyond the maximum)."""
    u = UNITS[units]
    h, d = abs(h), abs(d)
    hm = 0.0 if h > u.h_max else u.h_min / max(h, u.h_min)
    vm = 0.0 if (v > u.v_max or v < 0) else 1.0 - u.v_slope * abs(v - u.v_opt)
    dm = 0.0 if d > u.d_max else 0.82 + u.d_coef / max(d, u.d_min)
    am = 0.0 if a > 135.0 else 1.0 - 0.0032 * a
    return {"HM": hm, "VM": vm, "DM": dm, "AM": am}


def rwl(h: float, v: float, d: float, a: float = 0.0, fm: float = 1.0, cm: float = 1.0,
        units: str = "metric") -> float:
    """Recommended weight limit (kg or lb) at one end of a lift."""
    m = multipliers(h, v, d, a, units)
    return UNITS[units].lc * m["HM"] * m["VM"] * m["DM"] * m["AM"] * fm * cm


@dataclass(frozen=True)
class NioshResult:
    """RWL and LI at the origin (and destination) of one lift. Lengths in cm, weights in kg.

    lifting_index is None where the RWL is 0 (a geometry outside the equation's limits:
    the equation then allows no load); governing says which end set the LI.
    """

    load_kg: float
    h_origin_cm: float
    v_origin_cm: float
    h_destination_cm: float
    v_destination_cm: float
    d_cm: float
    origin: dict
    destination: dict
    rwl_kg: float
    lifting_index: float | None
    governing: str
    task: dict
    notes: tuple[str, ...]

    def as_dict(self) -> dict:
        d = asdict(self)
        d["notes"] = list(self.notes)
        return d


def _end(h: float, v: float, d: float, v_origin: float, task: NioshTask) -> dict:
    m = multipliers(h, v, d, task.asymmetry_deg)
    m["FM"] = frequency_multiplier(task.frequency, task.work_duration, v_origin)
    m["CM"] = coupling_multiplier(task.coupling, v)
    m["RWL_kg"] = UNITS["metric"].lc * float(np.prod([m[k] for k in ("HM", "VM", "DM", "AM", "FM", "CM")]))
    return m


def assess_lift(load_kg: float, origin: tuple[float, float], destination: tuple[float, float],
                task: NioshTask | None = None) -> NioshResult:
    """The NIOSH assessment of one lift (or lowering) of load_kg between two hand positions.

    origin, destination: (H, V) in m (horizontal distance of the hands from the midpoint
    between the ankles, hand height above the floor); converted to cm here.
    """
    task = NioshTask() if task is None else task
    (h0, v0), (h1, v1) = (100.0 * abs(origin[0]), 100.0 * origin[1]), (100.0 * abs(destination[0]),
                                                                        100.0 * destination[1])
    d = abs(v1 - v0)
    o, e = _end(h0, v0, d, v0, task), _end(h1, v1, d, v0, task)
    governing = "destination" if task.significant_control and e["RWL_kg"] < o["RWL_kg"] else "origin"
    limit = e["RWL_kg"] if governing == "destination" else o["RWL_kg"]
    notes = []
    u = UNITS["metric"]
    for name, value, lo, hi in (("H origin", h0, u.h_min, u.h_max), ("H destination", h1, u.h_min, u.h_max),
                                ("V origin", v0, 0.0, u.v_max), ("V destination", v1, 0.0, u.v_max),
                                ("D", d, u.d_min, u.d_max)):
        if value > hi:
            notes.append(f"{name} = {value:.0f} cm is beyond the equation's limit of {hi:g} cm (multiplier 0)")
        elif value < lo:
            notes.append(f"{name} = {value:.0f} cm is below {lo:g} cm; set to {lo:g} cm as the equation prescribes")
    return NioshResult(
        load_kg=float(load_kg), h_origin_cm=h0, v_origin_cm=v0, h_destination_cm=h1, v_destination_cm=v1, d_cm=d,
        origin=o, destination=e, rwl_kg=limit, lifting_index=float(load_kg) / limit if limit > 0 else None,
        governing=governing, task=task.as_dict(), notes=tuple(notes),
    )
