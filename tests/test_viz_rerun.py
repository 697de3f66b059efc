"""Rerun recordings read back from disk: entities, sample counts, values, blueprint, verify."""

from __future__ import annotations

import dataclasses
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from deliversim.model.skeleton import DOF_NAMES
from deliversim.motion.fixtures import arm_raise
from deliversim.motion.motion import concatenate
from deliversim.viz import log_rerun, trace_from_motion
from deliversim.viz.rerun_log import FOV_Y
from deliversim.viz.style import CHAINS

RERUN = Path(sys.executable).with_name("rerun")
BODY_ENTITIES = ("skeleton", "head", "box", "com", "cop/r", "cop/l", "grf/r", "grf/l")


@pytest.fixture(scope="module")
def motion(skeleton):
    """lift with the box, then a short 'place' phase without it."""
    a = arm_raise(skeleton, duration=0.4, rate=50.0)
    b = arm_raise(skeleton, duration=0.2, box_mass=0.0, rate=50.0, amplitude={"spine": 0.05})
    b = dataclasses.replace(b, phase=np.array(["place"] * len(b.time)))
    return concatenate([a, b])


@pytest.fixture(scope="module")
def trace(motion):
    """A replay trace on its own, coarser clock (every other sample)."""
    full = trace_from_motion(motion)
    sel = slice(None, None, 2)
    return {k: ({s: a[sel] for s, a in v.items()} if isinstance(v, dict) else v[sel]) for k, v in full.items()}


@pytest.fixture(scope="module")
def rrd(motion, trace, tmp_path_factory):
    return log_rerun(tmp_path_factory.mktemp("rrd") / "run.rrd", motion, trace)


def _chunks(path, store=None):
    reader = RrdReader(path)
    return list(reader.store(store=store).stream())


def _rows(path) -> dict[str, int]:
    """Temporal rows per entity (static chunks left out)."""
    rows: dict[str, int] = {}
    for ch in _chunks(path):
        if not ch.is_static and ch.num_rows:
            rows[ch.entity_path] = rows.get(ch.entity_path, 0) + ch.num_rows
    return rows


def _column(path, entity: str, column: str) -> tuple[np.ndarray, list]:
    """(time (s), values per row) of one component of one entity, in time order."""
    times, values = [], []
    for ch in _chunks(path):
        if ch.entity_path == entity and not ch.is_static:
            rb = ch.to_record_batch()
            times += rb.column("time").cast(pa.int64()).to_pylist()
            values += rb.column(column).to_pylist()
    order = np.argsort(times)
    return np.asarray(times, dtype=float)[order] * 1e-9, [values[i] for i in order]


def test_every_entity_has_one_row_per_sample(rrd, motion, trace):
    rows = _rows(rrd)
    n, m = len(motion.time), len(trace["time"])
    for source, count in (("prediction", n), ("mujoco", m)):
        for e in BODY_ENTITIES:
            assert rows[f"/world/{source}/{e}"] == count, (source, e)
        for d in DOF_NAMES:
            assert rows[f"/plots/q/{d}/{source}"] == count
        for d in DOF_NAMES[3:]:
            assert rows[f"/plots/tau/{d}/{source}"] == count
        for k in ("r_y", "r_z", "l_y", "l_z"):
            assert rows[f"/plots/grf/{k}/{source}"] == count
        assert f"/plots/tau/global_y/{source}" not in rows
    assert rows["/log/phase"] == 2


def test_series_values_and_times_round_trip(rrd, motion, trace):
    t, v = _column(rrd, "/plots/tau/knee_r/prediction", "Scalars:scalars")
    np.testing.assert_allclose(t, motion.time, atol=1e-9)
    np.testing.assert_array_equal(np.concatenate(v), motion.tau[:, DOF_NAMES.index("knee_r")])
    t, v = _column(rrd, "/plots/q/elbow/mujoco", "Scalars:scalars")
    np.testing.assert_allclose(t, trace["time"], atol=1e-9)
    np.testing.assert_allclose(np.concatenate(v), np.degrees(trace["qpos"][:, DOF_NAMES.index("elbow")]))
    _, v = _column(rrd, "/plots/grf/l_z/prediction", "Scalars:scalars")
    np.testing.assert_array_equal(np.concatenate(v), motion.grf()["l"][:, 1])


def test_box_shown_only_while_held_and_arrows_scaled_by_body_weight(rrd, motion):
    _, centers = _column(rrd, "/world/prediction/box", "Boxes3D:centers")
    held = motion.box_mass > 0
    assert [len(c) for c in centers] == held.astype(int).tolist()
    assert 0 < held.sum() < len(held)
    _, vectors = _column(rrd, "/world/prediction/grf/r", "Arrows3D:vectors")
    weight = motion.skeleton.total_mass * motion.skeleton.gravity
    fz = np.array([v[0][2] for v in vectors])
    np.testing.assert_allclose(fz, motion.grf()["r"][:, 1] / weight, rtol=1e-6)


def test_mujoco_skeleton_from_sites_matches_the_prediction(rrd):
    """Same qpos: the MJCF sites (mj_kinematics) and CasADi points draw the same figure."""
    tp, pred = _column(rrd, "/world/prediction/skeleton", "LineStrips3D:strips")
    tm, mj = _column(rrd, "/world/mujoco/skeleton", "LineStrips3D:strips")
    common = np.flatnonzero(np.isin(np.round(tp, 6), np.round(tm, 6)))
    assert len(common) == len(tm)
    for i, j in zip(common, range(len(tm)), strict=True):
        assert len(pred[i]) == len(mj[j]) == len(CHAINS)
        for a, b in zip(pred[i], mj[j], strict=True):
            np.testing.assert_allclose(np.array(a), np.array(b), atol=1e-5)  # float32 storage


def test_blueprint_has_side_view_and_time_series(rrd):
    reader = RrdReader(rrd)
    (bp,) = reader.blueprints()
    kinds, names = [], []
    for ch in reader.store(store=bp).stream():
        rb = ch.to_record_batch()
        if "ViewBlueprint:class_identifier" in rb.schema.names:
            kinds += [x[0] for x in rb.column("ViewBlueprint:class_identifier").to_pylist()]
            names += [x[0] for x in rb.column("ViewBlueprint:display_name").to_pylist()]
    assert kinds.count("3D") == 1
    assert kinds.count("TimeSeries") >= 8
    assert any("Knee torque" in n for n in names) and any("Vertical GRF" in n for n in names)


def test_plots_open_on_the_prediction_s_range_not_a_fallen_replay_s(motion, trace, tmp_path):
    """The torque and GRF plots' Y axes (ScalarAxis, read back) span the prediction's values
    plus Y_MARGIN, whatever the replay did: a replay whose feet hit the floor with 10^4 N
    (as a fallen forward replay's do) leaves them as they were; the viewer zooms out to it."""
    from deliversim.viz.rerun_log import Y_MARGIN

    fallen = {k: ({s: a.copy() for s, a in v.items()} if isinstance(v, dict) else v.copy()) for k, v in trace.items()}
    fallen["grf"]["r"][-3:, 1] = 4e4
    fallen["tau"][-3:, DOF_NAMES.index("knee_r")] = 1e5
    ranges = []
    reader = RrdReader(log_rerun(tmp_path / "fallen.rrd", motion, fallen))
    (bp,) = reader.blueprints()
    for ch in reader.store(store=bp).stream():
        rb = ch.to_record_batch()
        if "ScalarAxis:range" in rb.schema.names:
            ranges += [x[0] for x in rb.column("ScalarAxis:range").to_pylist() if x]
    assert len(ranges) == 8  # six torque plots, two GRF plots
    fz = np.concatenate([motion.grf()[s][:, 1] for s in "rl"])
    lo, hi = fz.min(), fz.max()
    pad = Y_MARGIN * (hi - lo)
    assert any(np.allclose(r, [lo - pad, hi + pad]) for r in ranges), ranges
    assert max(r[1] for r in ranges) < 4e4


def _eye(path) -> dict[str, np.ndarray]:
    """The side view's EyeControls3D fields, read back from the recording's blueprint."""
    reader = RrdReader(path)
    (bp,) = reader.blueprints()
    for ch in reader.store(store=bp).stream():
        rb = ch.to_record_batch()
        if "EyeControls3D:position" in rb.schema.names:
            return {n.split(":")[1]: np.asarray(rb.column(n).to_pylist()[0][0]) for n in rb.schema.names
                    if n.startswith("EyeControls3D:")}
    raise AssertionError("no EyeControls3D in the blueprint")


def test_side_view_frames_the_whole_body_over_the_whole_motion(skeleton, tmp_path):
    """A fixed camera from the side (+x), every body point of every sample inside Rerun's
    field of view, the body not lost in a far view (it fills at least a third of it)."""
    a = arm_raise(skeleton, duration=0.4, rate=50.0)
    walked = dataclasses.replace(a, q=a.q + np.r_[1.5, np.zeros(13)] * np.linspace(0, 1, len(a.time))[:, None])
    path = log_rerun(tmp_path / "walk.rrd", walked)
    eye = _eye(path)
    assert "tracking_entity" not in eye  # Rerun's tracking zooms in on the entity
    view = eye["look_target"] - eye["position"]
    dist = np.linalg.norm(view)
    view = view / dist
    assert np.degrees(np.arccos(-view[0])) < 20.0  # from the side, looking along -x
    right = np.cross(view, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, view)
    pts = np.concatenate([v for v in walked.points().values()])
    rel = np.column_stack([np.zeros(len(pts)), pts]) - eye["position"]
    depth = rel @ view
    half = np.tan(FOV_Y / 2)
    assert np.all(np.abs(rel @ right) / depth < half) and np.all(np.abs(rel @ up) / depth < half)
    height = pts[:, 1].max() - pts[:, 1].min()
    assert height / (2 * half * dist) > 1 / 3


def test_prediction_only_recording_has_no_mujoco(motion, tmp_path):
    path = log_rerun(tmp_path / "pred.rrd", motion)
    rows = _rows(path)
    assert rows["/world/prediction/skeleton"] == len(motion.time)
    assert not any("mujoco" in e for e in rows)
    assert not list(tmp_path.glob(".*tmp*"))


def test_bad_trace_is_refused_before_writing(motion, trace, tmp_path):
    bad = dict(trace, tau=trace["tau"][:, :11])
    with pytest.raises(ValueError, match="'tau' must have shape"):
        log_rerun(tmp_path / "bad.rrd", motion, bad)
    assert not list(tmp_path.iterdir())


@pytest.mark.skipif(not RERUN.exists(), reason="rerun CLI not installed next to the interpreter")
def test_rerun_cli_verifies_the_file(rrd, tmp_path):
    env = dict(os.environ, XDG_CONFIG_HOME=str(tmp_path / "config"), XDG_DATA_HOME=str(tmp_path / "data"))
    subprocess.run([str(RERUN), "analytics", "disable"], env=env, check=True, capture_output=True, timeout=60)
    out = subprocess.run([str(RERUN), "rrd", "verify", str(rrd)], env=env, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert "verified without error" in out.stdout + out.stderr
    shutil.rmtree(tmp_path / "data", ignore_errors=True)
