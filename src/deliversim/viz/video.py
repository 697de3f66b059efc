"""Off-screen video of a motion in the MuJoCo twin (EGL or OSMesa), written as mp4.

Frames: frame k shows the motion at t0 + k / fps for k = 0 .. K-1 with
K = floor(duration * fps + 1e-6) + 1 (see ``frame_times``): the first and, when the
duration is a whole number of frame periods, the last instant are both shown, no frame
lies past the end, and a 1.0 s motion at 30 fps gives 31 frames. The trace is linearly
interpolated at the frame times.

Ghost and caption: ``render_video(..., ghost=q_pred, phase=...)`` draws a second pose (the
prediction) as translucent GHOST_RGBA geoms into the same scene (``mjv_addGeoms``) and
writes "phase  t = 1.23 s" into the top-left corner of each frame.

Rendering quality (Mesa's software rasteriser, 640x480, 2 cores; scripts/bench_video.py):
'fast' (default) turns off multisampling, shadows and the floor reflection (about 20 ms
a frame, 25 ms with the H.264 encoding on an idle machine); 'high' keeps the MJCF's look
(4x multisampling, 1024 shadow map, reflective floor; about 95 ms).
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from deliversim.model.skeleton import N_DOF, Skeleton
from deliversim.viz.gl import HINT, GLUnavailableError, select_gl_backend
from deliversim.viz.twin import load_scene

CAMERAS = ("side", "side_fixed", "perspective")
# H.264 'veryfast' encodes in half the time of the default preset here, and the flat-shaded
# frames come out smaller too.
ENCODER_ARGS = "-preset veryfast"
# Render presets: multisampling (offsamples), and the scene flags turned off.
GHOST_RGBA = (0.3, 0.6, 1.0, 0.35)  # the prediction's colour and opacity
QUALITY = {
    "high": (None, ()),  # as the MJCF sets it: 4x multisampling, shadows, reflective floor
    "fast": (0, ("mjRND_SHADOW", "mjRND_REFLECTION")),
}


def frame_times(t0: float, t1: float, fps: float) -> np.ndarray:
    """Frame times (s), (K,): t0 + k / fps for k = 0 .. floor((t1 - t0) * fps + 1e-6)."""
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps}")
    k = int(np.floor((t1 - t0) * fps + 1e-6)) + 1
    return t0 + np.arange(k) / fps


def sample_trace(time: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Linear interpolation of values (M, n) over time (M,) at times ``at`` (K,) -> (K, n)."""
    values = np.asarray(values, dtype=float).reshape(len(time), -1)
    return np.stack([np.interp(at, time, values[:, j]) for j in range(values.shape[1])], axis=1)


def _box_mass_at(box_mass, time: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Box mass (K,) at the frame times: scalar, or per sample (M,) held (not blended)."""
    b = np.asarray(box_mass, dtype=float)
    if b.ndim == 0:
        return np.full(len(at), float(b))
    if b.shape != time.shape:
        raise ValueError(f"box_mass must be a scalar or shape {time.shape}, got {b.shape}")
    idx = np.clip(np.searchsorted(time, at + 1e-9, side="right") - 1, 0, len(time) - 1)
    return b[idx]


def _caption(frame: np.ndarray, text: str) -> np.ndarray:
    """frame (H, W, 3) uint8 with text drawn at the top left (white on a dark band)."""
    from PIL import Image, ImageDraw, ImageFont

    img = Image.fromarray(frame)
    draw = ImageDraw.Draw(img)
    font = ImageFont.load_default(size=max(12, frame.shape[0] // 24))
    box = draw.textbbox((10, 8), text, font=font)
    draw.rectangle((box[0] - 6, box[1] - 4, box[2] + 6, box[3] + 4), fill=(20, 20, 20))
    draw.text((10, 8), text, fill=(255, 255, 255), font=font)
    return np.asarray(img)


def captions(time: np.ndarray, phase: np.ndarray, at: np.ndarray) -> list[str]:
    """'phase  t = 1.23 s' at each frame time at (K,); phase (M,) over time (M,)."""
    idx = np.clip(np.searchsorted(time, at + 1e-9, side="right") - 1, 0, len(time) - 1)
    return [f"{phase[i]}  t = {t:.2f} s" for i, t in zip(idx, at, strict=True)]


class FrameRenderer:
    """Renders qpos (14,) to RGB frames (height, width, 3) uint8 with one camera of the
    twin of ``skeleton`` (None: the packaged skeleton).

    Owns an MjData and a ``mujoco.Renderer``; call ``close()`` (or use ``with``).
    """

    def __init__(self, camera: str = "side", width: int = 640, height: int = 480, quality: str = "fast",
                 skeleton: Skeleton | None = None):
        if camera not in CAMERAS:
            raise ValueError(f"camera must be one of {CAMERAS}, got {camera!r}")
        if quality not in QUALITY:
            raise ValueError(f"quality must be one of {tuple(QUALITY)}, got {quality!r}")
        select_gl_backend()
        import mujoco

        self._mj = mujoco
        # A private copy: the box mass and colour are changed per frame.
        self.model = copy.deepcopy(load_scene(skeleton))
        off = self.model.vis.global_
        if width > off.offwidth or height > off.offheight:
            raise ValueError(f"video size {width}x{height} exceeds the twin's offscreen buffer "
                             f"{off.offwidth}x{off.offheight}")
        samples, off_flags = QUALITY[quality]
        if samples is not None:
            self.model.vis.quality.offsamples = samples
        self._off = [getattr(mujoco.mjtRndFlag, f) for f in off_flags]
        self.data = mujoco.MjData(self.model)
        self._ghost = mujoco.MjData(self.model)
        self._vopt, self._pert = mujoco.MjvOption(), mujoco.MjvPerturb()
        self.camera = camera
        self._box_body = self.model.body("box").id
        self._box_geom = self.model.geom("box").id
        self._box_rgba = self.model.geom_rgba[self._box_geom].copy()
        try:
            self.renderer = mujoco.Renderer(self.model, height, width)
        except Exception as e:  # any GL failure means the same to the user
            raise GLUnavailableError(f"{HINT} (MuJoCo said: {e})") from e

    def render(self, qpos: np.ndarray, box_mass: float, ghost: np.ndarray | None = None,
               caption: str | None = None) -> np.ndarray:
        """One frame at qpos (14,) (m, rad); the box is hidden when box_mass <= 0 (kg).

        ghost (14,): a second pose drawn translucent (GHOST_RGBA); caption: text at the top left.
        """
        mj, m, d = self._mj, self.model, self.data
        m.body_mass[self._box_body] = max(box_mass, 0.0)
        m.geom_rgba[self._box_geom] = self._box_rgba if box_mass > 0 else (0, 0, 0, 0)
        d.qpos[:] = qpos
        d.qvel[:] = 0.0
        mj.mj_forward(m, d)
        self.renderer.update_scene(d, camera=self.camera)
        scn = self.renderer.scene
        if ghost is not None:
            g = self._ghost
            g.qpos[:] = ghost
            mj.mj_kinematics(m, g)
            n0 = scn.ngeom
            mj.mjv_addGeoms(m, g, self._vopt, self._pert, mj.mjtCatBit.mjCAT_DYNAMIC, scn)
            for i in range(n0, scn.ngeom):
                scn.geoms[i].rgba[:] = GHOST_RGBA if scn.geoms[i].rgba[3] > 0 else 0.0
        for f in self._off:
            scn.flags[f] = 0
        frame = self.renderer.render()
        return frame if caption is None else _caption(frame, caption)

    def close(self) -> None:
        self.renderer.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def render_video(path: str | Path, qpos: np.ndarray, time: np.ndarray, box_mass=0.0, *, fps: float = 30.0,
                 camera: str = "side", width: int = 640, height: int = 480, quality: str = "fast",
                 skeleton: Skeleton | None = None, ghost: np.ndarray | None = None,
                 phase: np.ndarray | None = None) -> int:
    """Render qpos (M, 14) over time (M,) (s) to an mp4 at ``path``; return the frame count.

    ghost (M, 14): a second motion on the same times drawn translucent (the prediction
    beside a simulation); phase (M,): phase names; given, each frame gets the caption of
    the module docstring.

    box_mass: kg, a scalar or one value per sample (M,) (the box is hidden where 0).
    camera: 'side' (follows the body), 'side_fixed' or 'perspective' (MJCF cameras).
    width, height: pixels (at most the twin's 1280x720 offscreen buffer).
    quality: 'fast' (no multisampling, shadows or reflection) or 'high' (the MJCF's own
    look); see the module docstring.
    skeleton: the body whose MuJoCo twin is drawn (None: the packaged skeleton).
    The frame count and frame times are those of ``frame_times`` (module docstring).
    The file is written whole: frames go to a temporary file renamed at the end.
    """
    import imageio_ffmpeg
    import mediapy

    time = np.asarray(time, dtype=float)
    qpos = np.asarray(qpos, dtype=float)
    if time.ndim != 1 or len(time) < 1 or np.any(np.diff(time) <= 0):
        raise ValueError("time must be (M,) strictly increasing")
    if qpos.shape != (len(time), N_DOF):
        raise ValueError(f"qpos must have shape ({len(time)}, {N_DOF}), got {qpos.shape}")
    at = frame_times(time[0], time[-1], fps)
    q = sample_trace(time, qpos, at)
    box = _box_mass_at(box_mass, time, at)
    gq = None if ghost is None else sample_trace(time, ghost, at)
    text = [None] * len(at) if phase is None else captions(time, np.asarray(phase), at)
    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    with FrameRenderer(camera, width, height, quality, skeleton) as fr:
        try:
            with mediapy.VideoWriter(tmp, shape=(height, width), fps=fps, ffmpeg_args=ENCODER_ARGS) as writer:
                for k in range(len(at)):
                    writer.add_image(fr.render(q[k], float(box[k]), None if gq is None else gq[k], text[k]))
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
    tmp.replace(path)
    return len(at)
