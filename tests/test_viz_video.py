"""Off-screen video in the MuJoCo twin: real mp4s read back with mediapy."""

from __future__ import annotations

import ctypes.util

import imageio_ffmpeg
import mediapy
import numpy as np
import pytest

from deliversim.motion.fixtures import arm_raise
from deliversim.viz import GLUnavailableError, frame_times, render_video, select_gl_backend
from deliversim.viz.video import FrameRenderer

W, H, FPS = 320, 240, 20.0


@pytest.fixture(scope="module")
def walkish(skeleton):
    """The arm-raise fixture with the legs apart (drawing only), so both legs show."""
    m = arm_raise(skeleton, duration=0.5, rate=100.0)
    q = m.q.copy()
    q[:, 6], q[:, 10] = -0.3, 0.3  # hip_r forward, hip_l back
    return q, m.time


def _read(path) -> np.ndarray:
    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    return mediapy.read_video(path).astype(int)


def _masks(frame: np.ndarray) -> dict[str, np.ndarray]:
    """Pixels of the right limbs (blue), left limbs (red) and box (brown) of the MJCF."""
    r, g, b = frame[..., 0], frame[..., 1], frame[..., 2]
    return {
        "right": (b - r > 130) & (b > 150),
        "left": (r - b > 100) & (r > 150) & (r - g > 80),
        "box": (r > 120) & (r - b > 80) & (g - b > 40) & (g > 80) & (r - g > 20),
    }


def test_frame_times_definition():
    np.testing.assert_allclose(frame_times(0.0, 1.0, 30), np.arange(31) / 30)
    assert len(frame_times(2.0, 2.99, 30)) == 30  # no frame past the end
    assert len(frame_times(0.0, 0.0, 30)) == 1
    with pytest.raises(ValueError, match="fps"):
        frame_times(0.0, 1.0, 0)


@pytest.mark.parametrize("camera", ["side", "perspective"])
def test_video_has_duration_times_fps_frames_showing_both_sides_and_the_box(walkish, tmp_path, camera):
    """Every frame shows the right and left limbs and the box (> 100 px each at 320x240).

    The perspective camera looks from the front right: from behind (as it once was) the
    box held in front of the body hid behind the trunk, right arm and right leg (43 px of
    the 0.24 m box in one frame)."""
    q, t = walkish
    path = tmp_path / f"{camera}.mp4"
    n = render_video(path, q, t, 8.0, fps=FPS, camera=camera, width=W, height=H)
    video = _read(path)
    expected = int(np.floor((t[-1] - t[0]) * FPS + 1e-6)) + 1
    assert n == expected == video.shape[0]
    assert video.shape[1:] == (H, W, 3)
    for frame in video:
        assert frame.std() > 15  # not blank
        masks = _masks(frame)
        for part in ("right", "left", "box"):
            assert masks[part].sum() > 100, part
    # The figure moves (the arm rises) while the background stays put.
    moved = np.abs(video[-1] - video[0]).max(axis=-1) > 60
    assert moved.sum() > 200
    assert moved[: H // 6].sum() == 0  # the sky at the top does not change


def test_last_frame_shows_the_last_sample_and_box_hides_at_zero_mass(walkish, tmp_path):
    q, t = walkish
    path = tmp_path / "nobox.mp4"
    render_video(path, q, t, 0.0, fps=FPS, width=W, height=H)
    video = _read(path)
    assert all(_masks(f)["box"].sum() < 10 for f in video)
    with FrameRenderer("side", W, H) as fr:
        last, first = fr.render(q[-1], 0.0).astype(int), fr.render(q[0], 0.0).astype(int)
    assert np.abs(video[-1] - last).mean() < 2.0  # only compression noise
    assert np.abs(video[-1] - first).mean() > 2 * np.abs(video[-1] - last).mean()


def test_bad_inputs_are_refused(walkish, tmp_path):
    q, t = walkish
    with pytest.raises(ValueError, match="qpos must have shape"):
        render_video(tmp_path / "a.mp4", q[:, :13], t)
    with pytest.raises(ValueError, match="camera must be one of"):
        render_video(tmp_path / "a.mp4", q, t, camera="top")
    with pytest.raises(ValueError, match="exceeds the twin's offscreen buffer"):
        render_video(tmp_path / "a.mp4", q, t, width=1920, height=1080)
    with pytest.raises(ValueError, match="box_mass must be a scalar"):
        render_video(tmp_path / "a.mp4", q, t, box_mass=np.ones(3))
    assert not list(tmp_path.iterdir())


def test_gl_selection_respects_the_user_and_names_packages_when_none(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert select_gl_backend() == "osmesa"
    monkeypatch.delenv("MUJOCO_GL")
    monkeypatch.setattr(ctypes.util, "find_library", lambda name: None)
    with pytest.raises(GLUnavailableError, match="libegl1 libopengl0 libgl1-mesa-dri.*libosmesa6"):
        select_gl_backend()


def test_video_shows_the_simulation_with_the_prediction_as_a_ghost(skeleton, tmp_path):
    """The replay's video: the frame count of frame_times, each frame the MuJoCo state with
    the prediction drawn translucent over it and a phase / time caption."""
    from deliversim.validate import forward_replay

    motion = arm_raise(skeleton, duration=0.5)
    fw = forward_replay(motion)
    path = tmp_path / "sim.mp4"
    phase = motion.phase[0:1].repeat(len(fw.time))
    n = render_video(path, fw.q, fw.time, 8.0, fps=FPS, width=W, height=H, ghost=fw.q_ref, phase=phase)
    video = _read(path)
    assert n == len(video) == len(frame_times(fw.time[0], fw.time[-1], FPS))
    k = n // 2
    at = frame_times(fw.time[0], fw.time[-1], FPS)[k]
    j = int(round((at - fw.time[0]) / (fw.time[1] - fw.time[0])))
    with FrameRenderer("side", W, H) as fr:
        sim = fr.render(fw.q[j], 8.0, fw.q_ref[j], f"{phase[0]}  t = {at:.2f} s").astype(int)
        bare = fr.render(fw.q[j], 8.0).astype(int)
        moved = fw.q[j].copy()
        moved[4] -= 0.8  # the arm elsewhere: a different pose
        other = fr.render(moved, 8.0, fw.q_ref[j]).astype(int)
    cap = (slice(0, 30), slice(0, 160))  # the caption's corner
    assert np.abs(video[k] - sim).mean() < 3.0  # the decoded frame is that render
    assert np.abs(video[k][cap] - sim[cap]).mean() < 0.3 * np.abs(sim[cap] - bare[cap]).mean()  # caption
    assert np.abs(video[k] - other).mean() > np.abs(video[k] - sim).mean()  # the simulated pose
    with FrameRenderer("side", W, H) as fr:
        ghosted = fr.render(fw.q[j], 8.0, moved).astype(int)
    arm = np.abs(ghosted - bare).max(axis=-1) > 30
    assert 50 < arm.sum() < 0.2 * W * H  # the ghost shows, translucent, where only it is
