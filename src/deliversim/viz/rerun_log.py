"""A Rerun recording (.rrd) of a prediction and, optionally, its MuJoCo replay.

Entities (SOURCE is 'prediction' or 'mujoco'; 3-D frame: x lateral (the person's right),
y forward, z up, m; each side drawn at its own x, as in the MuJoCo twin):

    world/SOURCE/skeleton       LineStrips3D, 6 strips (left leg, hips, trunk, right leg,
                                shoulders, arm); right blue, left red, trunk and arm grey
    world/SOURCE/head           Points3D, 1 (radius 0.1 m)
    world/SOURCE/box            Boxes3D (wireframe), 1 while the box is held (box_mass > 0), else 0
    world/SOURCE/com            Points3D, 1: centre of mass of the body without the box
    world/SOURCE/cop/{r,l}      Points3D, 1 while the foot carries load, else 0
    world/SOURCE/grf/{r,l}      Arrows3D from the CoP, 1 m per body weight, 1 or 0
                                (CoP and arrows drawn at x = +-0.3 m, beside the legs,
                                where an upright arrow does not hide inside the shank)
    plots/q/<dof>/SOURCE        Scalars: joint angle (deg); global_y, global_z in m
    plots/tau/<joint>/SOURCE    Scalars: joint torque (N m), the 11 actuated joints
    plots/grf/<r|l>_<y|z>/SOURCE  Scalars: ground reaction force (N)
    log/phase                   TextLog: one entry where each phase starts

Every temporal entity has one row per sample (prediction: N, mujoco: M) on the ``time``
timeline (duration, s). The file opens on a blueprint: a side view of both skeletons that
frames the whole body over the whole motion (side_eye), torque and GRF plots, the phase log.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from deliversim.model.skeleton import ACTUATED_DOFS, DOF_NAMES, SIDES
from deliversim.motion.motion import Motion
from deliversim.viz.phases import phase_spans
from deliversim.viz.style import (
    BOX,
    BOX_EDGE,
    CHAIN_COLOR,
    CHAINS,
    HEAD_RADIUS,
    POINTS_NEEDED,
    SIDE_COLOR,
    chain_polylines_3d,
    faded,
    rgb255,
)
from deliversim.viz.trace import box_mass_at, check_trace

APP_ID = "deliversim"
SOURCES = ("prediction", "mujoco")
Y_MARGIN = 0.15  # the torque and GRF plots open on the prediction's range and this much of it more
GRF_KEYS = tuple(f"{s}_{a}" for s in SIDES for a in ("y", "z"))
UPPER = ("spine", "shoulder", "elbow")
_SERIES_COLOR = {"spine": (0.25, 0.25, 0.25), "shoulder": (1.0, 0.5, 0.05), "elbow": (0.58, 0.4, 0.74),
                 "global_rot": (0.17, 0.63, 0.17), "global_y": (0.09, 0.75, 0.81), "global_z": (0.55, 0.34, 0.29)}
GRF_X = {"r": 0.30, "l": -0.30}  # m, lateral drawing position of CoP and GRF arrows
# Per source: colour strength (1 = as is, less = blended towards white), strip radius (m).
# Rerun draws lines opaque, so the replay is told apart by light colours and thick lines.
_LOOK = {"prediction": (1.0, 0.012), "mujoco": (0.45, 0.024)}
# Side view (side_eye): Rerun's default vertical field of view (its Eye::DEFAULT_FOV_Y), the
# camera's turn from +x towards -y (so the two sides and the GRF arrows separate) and up.
FOV_Y = np.radians(55.0)
EYE_YAW, EYE_PITCH = np.radians(11.0), np.radians(8.0)
FRAME_MARGIN = 0.15  # m around the body's points


def _series_color(name: str, source: str) -> list[int]:
    c = SIDE_COLOR[name[0]] if name[:2] in ("r_", "l_") else (
        SIDE_COLOR[name[-1]] if name[-2:] in ("_r", "_l") else _SERIES_COLOR.get(name, (0.3, 0.3, 0.3)))
    return rgb255(faded(c, _LOOK[source][0]))


def _time(t: np.ndarray) -> list:
    return [rr.TimeColumn("time", duration=np.asarray(t, dtype=float))]


def _one_or_none(values: np.ndarray, present: np.ndarray) -> tuple[np.ndarray, list[int]]:
    """Rows of values (N, 3) where present (N,) and the partition lengths (1 or 0)."""
    return values[present], present.astype(int).tolist()


def log_body(rec: rr.RecordingStream, root: str, time: np.ndarray, points: dict[str, np.ndarray],
             com: np.ndarray, box_mass: np.ndarray, grf: dict, cop: dict, body_weight: float, source: str) -> None:
    """The 3-D picture of one source under ``root`` (see the module docstring).

    points: name -> (N, 2) (y, z) m; com (N, 2) m; box_mass (N,) kg; grf side -> (N, 2) N;
    cop side -> (N,) m (NaN off the ground); body_weight N (arrow scale: 1 m per weight).
    """
    strength, radius = _LOOK[source]
    n = len(time)

    def light(c):
        return rgb255(faded(c, strength))

    idx = _time(time)
    polys = chain_polylines_3d(points)
    strips = [polys[name][i] for i in range(n) for name in CHAINS]
    rec.log(f"{root}/skeleton", rr.LineStrips3D.from_fields(
        colors=[light(CHAIN_COLOR[c]) for c in CHAINS], radii=[radius] * len(CHAINS)), static=True)
    rec.send_columns(f"{root}/skeleton", idx, rr.LineStrips3D.columns(strips=strips).partition([len(CHAINS)] * n))

    def at_x(x: float, yz: np.ndarray) -> np.ndarray:
        return np.column_stack([np.full(len(yz), x), yz])

    head = light(faded(CHAIN_COLOR["trunk"], 0.5))
    rec.log(f"{root}/head", rr.Points3D.from_fields(radii=[HEAD_RADIUS], colors=[head]), static=True)
    rec.send_columns(f"{root}/head", idx, rr.Points3D.columns(positions=at_x(0.0, points["head"])))
    rec.log(f"{root}/com", rr.Points3D.from_fields(radii=[0.03], colors=[light((0.95, 0.75, 0.0))],
                                                   labels=["CoM"], show_labels=False), static=True)
    rec.send_columns(f"{root}/com", idx, rr.Points3D.columns(positions=at_x(0.0, com)))
    held = np.asarray(box_mass) > 0
    centers, lengths = _one_or_none(at_x(0.0, points["hand"]), held)
    # half_sizes per row, not static: a static half size alone would draw a box at the origin.
    # Wireframe: Rerun draws solids opaque, and a solid box would hide the arm and trunk.
    rec.log(f"{root}/box", rr.Boxes3D.from_fields(colors=[light(BOX)], radii=[0.006],
                                                  fill_mode=rr.components.FillMode.MajorWireframe), static=True)
    half = np.full((len(centers), 3), BOX_EDGE / 2)
    rec.send_columns(f"{root}/box", idx, rr.Boxes3D.columns(centers=centers, half_sizes=half).partition(lengths))
    for s in SIDES:
        on = ~np.isnan(cop[s])
        origin = at_x(GRF_X[s], np.column_stack([np.where(on, cop[s], 0.0), np.zeros(n)]))
        o, lengths = _one_or_none(origin, on)
        vec = np.column_stack([np.zeros(n), grf[s] / body_weight])[on]
        color = light(SIDE_COLOR[s])
        rec.log(f"{root}/cop/{s}", rr.Points3D.from_fields(radii=[0.025], colors=[color]), static=True)
        rec.send_columns(f"{root}/cop/{s}", idx, rr.Points3D.columns(positions=o).partition(lengths))
        rec.log(f"{root}/grf/{s}", rr.Arrows3D.from_fields(radii=[0.015], colors=[color]), static=True)
        rec.send_columns(f"{root}/grf/{s}", idx, rr.Arrows3D.columns(origins=o, vectors=vec).partition(lengths))


def _angles(q: np.ndarray) -> np.ndarray:
    """q (N, 14) in rad/m -> deg for rotations, m for the two translations."""
    out = np.degrees(q)
    out[:, :2] = q[:, :2]
    return out


def log_series(rec: rr.RecordingStream, time: np.ndarray, q: np.ndarray, tau: np.ndarray, grf: dict,
               source: str) -> None:
    """plots/q, plots/tau, plots/grf of one source; q, tau (N, 14), grf side -> (N, 2)."""
    idx = _time(time)
    series = {f"plots/q/{d}/{source}": (d, v) for d, v in zip(DOF_NAMES, _angles(q).T, strict=True)}
    series.update({f"plots/tau/{DOF_NAMES[j]}/{source}": (DOF_NAMES[j], tau[:, j]) for j in ACTUATED_DOFS})
    series.update({f"plots/grf/{k}/{source}": (k, grf[k[0]][:, "yz".index(k[2])]) for k in GRF_KEYS})
    for path, (name, v) in series.items():
        rec.log(path, rr.SeriesLines(names=f"{name} ({source})", colors=[_series_color(name, source)],
                                     widths=[2.0 if source == "prediction" else 1.5]), static=True)
        rec.send_columns(path, idx, rr.Scalars.columns(scalars=np.asarray(v, dtype=float)))


def _plot(name: str, paths: list[str], unit: str, legend: bool = False,
          values: np.ndarray | None = None) -> rrb.TimeSeriesView:
    """A plot of the given series; without legend (it hides the curves) the name says the
    colours. values (any shape): the prediction's, whose range (Y_MARGIN more on each side)
    the plot opens on, so that a fallen replay's impacts (10^4 N) do not flatten it; the
    viewer zooms out to them."""
    axis = None
    if values is not None:
        lo, hi = float(np.min(values)), float(np.max(values))
        pad = Y_MARGIN * (hi - lo) if hi > lo else 1.0
        axis = rrb.ScalarAxis(range=(lo - pad, hi + pad), zoom_lock=False)
    return rrb.TimeSeriesView(name=f"{name} ({unit})", origin="plots", contents=paths, axis_y=axis,
                              plot_legend=rrb.PlotLegend(rrb.Corner2D.LeftTop, visible=legend))


def side_eye(points: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(eye position, look target) (3,) m of a fixed side view that frames the whole body
    over the whole motion: points name -> (N, 2) (y, z) m, as Motion.points(). The eye is
    on +x, EYE_YAW towards the back and EYE_PITCH above the target, far enough that the
    box around every point (plus FRAME_MARGIN) fits in Rerun's FOV_Y (and as wide)."""
    yz = np.concatenate([np.asarray(v)[:, :2] for v in points.values()])
    lo = np.array([yz[:, 0].min() - FRAME_MARGIN, 0.0])
    hi = np.array([yz[:, 0].max() + FRAME_MARGIN, yz[:, 1].max() + HEAD_RADIUS + FRAME_MARGIN])
    target = np.array([0.0, *(lo + hi) / 2])
    # The box's corners seen from the eye must lie within half the field of view; from a
    # yawed and pitched eye the near corners come closer, hence the factor 1.15.
    dist = 1.15 * float(np.max(hi - lo)) / (2 * np.tan(FOV_Y / 2))
    d = np.array([np.cos(EYE_PITCH) * np.cos(EYE_YAW), -np.cos(EYE_PITCH) * np.sin(EYE_YAW), np.sin(EYE_PITCH)])
    return target + dist * d, target


def blueprint(prediction: Motion, with_mujoco: bool) -> rrb.Blueprint:
    """The layout the file opens on.

    Left: side view of world/ (a fixed camera on +x that frames the whole body over the
    whole motion, side_eye), phase log and joint angles below. Right: a grid of torque
    plots (spine, shoulder and elbow, hip, knee, ankle, MTP) and GRF (vertical, fore-aft),
    legends off (they hide the curves; the side view's name says the colours: right
    blue, left red, the MuJoCo replay lighter).
    """
    position, target = side_eye(prediction.points())
    eye = rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=position, look_target=target,
                            eye_up=(0.0, 0.0, 1.0))
    title = "Side view; right blue, left red" + ("; dark: prediction, light: MuJoCo replay" if with_mujoco else "")
    side = rrb.Spatial3DView(name=title, origin="world", eye_controls=eye, background=[255, 255, 255],
                             line_grid=rrb.LineGrid3D(visible=True, spacing=0.25, color=[200, 200, 200, 255]))

    def tau(name, *dofs):
        cols = [DOF_NAMES.index(d) for d in dofs]
        return _plot(name, [f"plots/tau/{d}/**" for d in dofs], "N m", values=prediction.tau[:, cols])

    grf = prediction.grf()

    def force(name, axis):
        k = "yz".index(axis)
        return _plot(name, [f"plots/grf/r_{axis}/**", f"plots/grf/l_{axis}/**"], "N",
                     values=np.stack([grf["r"][:, k], grf["l"][:, k]]))

    plots = rrb.Grid(
        tau("Spine torque", "spine"),
        tau("Shoulder (orange), elbow (purple)", "shoulder", "elbow"),
        tau("Hip torque", "hip_r", "hip_l"),
        tau("Knee torque", "knee_r", "knee_l"),
        tau("Ankle torque", "ankle_r", "ankle_l"),
        tau("MTP torque", "mtp_r", "mtp_l"),
        force("Vertical GRF", "z"),
        force("Fore-aft GRF", "y"),
        grid_columns=2,
    )
    below = rrb.Tabs(
        rrb.TextLogView(name="Phases", origin="log"),
        _plot("Joint angles", ["plots/q/**", "- plots/q/global_y/**", "- plots/q/global_z/**"], "deg", legend=True),
        _plot("Pelvis position", ["plots/q/global_y/**", "plots/q/global_z/**"], "m", legend=True),
    )
    left = rrb.Vertical(side, below, row_shares=[3.0, 1.0])
    return rrb.Blueprint(rrb.Horizontal(left, plots, column_shares=[1.0, 1.1]),
                         rrb.TimePanel(timeline="time", state="collapsed", play_state="playing", loop_mode="all"),
                         collapse_panels=True)


def log_rerun(path: str | Path, prediction: Motion, mujoco: dict | None = None) -> Path:
    """Write a Rerun recording of the prediction (and the MuJoCo replay trace) to ``path``.

    mujoco: the forward replay's trace, format in deliversim.viz.trace; its skeleton comes
    from the MJCF sites of the prediction's skeleton's twin, placed by
    ``mujoco.mj_kinematics`` from the trace's qpos. The file is
    written to a temporary name and renamed when complete. Returns the path.
    """
    path = Path(path)
    trace = None if mujoco is None else check_trace(mujoco)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    rec = rr.RecordingStream(APP_ID)
    rec.set_log_time_enabled(False)
    rec.save(tmp, default_blueprint=blueprint(prediction, trace is not None))
    rec.send_recording_name(f"deliversim: {', '.join(prediction.phases)}")
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    skel = prediction.skeleton
    weight = skel.total_mass * skel.gravity
    pts = prediction.points()
    log_body(rec, "world/prediction", prediction.time, pts, pts["com"], prediction.box_mass, prediction.grf(),
             prediction.cop(), weight, "prediction")
    log_series(rec, prediction.time, prediction.q, prediction.tau, prediction.grf(), "prediction")
    if trace is not None:
        from deliversim.viz.twin import body_com, load_scene, site_points

        model = load_scene(skel)
        mpts = site_points(trace["qpos"], POINTS_NEEDED, model)
        log_body(rec, "world/mujoco", trace["time"], mpts, body_com(trace["qpos"], model),
                 box_mass_at(trace, prediction),
                 trace["grf"], trace["cop"], weight, "mujoco")
        log_series(rec, trace["time"], trace["qpos"], trace["tau"], trace["grf"], "mujoco")
    for sp in phase_spans(prediction.time, prediction.phase):
        rec.set_time("time", duration=sp.start)
        rec.log("log/phase", rr.TextLog(f"{sp.name}: {sp.start:.2f}-{sp.end:.2f} s", level=rr.TextLogLevel.INFO))
    rec.flush()
    rec.disconnect()
    tmp.replace(path)
    return path
