"""Offscreen rendering of replays and atomic video files (mp4 through imageio-ffmpeg, or gif).

Headless: ``pepper_sim`` sets ``MUJOCO_GL=egl`` when unset. Any resolution works: the model's
offscreen buffer (``visual/global offwidth/offheight``) is raised before a larger renderer is made.
Cameras: ``front`` (the scene's camera looking at the robot from +x) or ``head`` (Pepper's
``CameraTop``); any other camera name of the model is accepted as is.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import imageio.v3 as iio
import mujoco
import numpy as np

from pepper_sim.atomic_io import atomic_write

if TYPE_CHECKING:
    from pepper_sim.simulator import PepperSimulator, ReplayResult

CAMERAS = {"front": "front", "head": "CameraTop"}
VIDEO_SUFFIXES = (".mp4", ".gif")
MAX_SIZE = 8192  # pixels per side


class RenderError(ValueError):
    """A camera, size, frame rate or video path is invalid; the message names it."""


def camera_id(model: mujoco.MjModel, camera: str) -> int:
    """Id of ``camera`` ("front", "head" or a camera name of the model)."""
    name = CAMERAS.get(camera, camera)
    cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
    if cid < 0:
        raise RenderError(f"field 'camera': {camera!r} is not one of {sorted(CAMERAS)} nor a camera of the model")
    return cid


def shadow_size(model: mujoco.MjModel, width: int, height: int) -> int:
    """Shadow-map side for an image: a power of two >= 1.6 x its larger side, capped by the scene's setting.

    A 4096 map costs a software renderer more than a small image itself; 1.6 x keeps shadows crisp.
    """
    need = 1 << int(np.ceil(np.log2(1.6 * max(width, height))))
    return int(min(model.vis.quality.shadowsize, max(need, 256)))


def _check_size(width: int, height: int) -> tuple[int, int]:
    for name, value in (("width", width), ("height", height)):
        if not isinstance(value, int | np.integer) or not 1 <= value <= MAX_SIZE:
            raise RenderError(f"field '{name}': must be an integer in 1..{MAX_SIZE}, got {value!r}")
    return int(width), int(height)


def make_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """A ``mujoco.Renderer`` of any size, raising the model's offscreen buffer where needed."""
    width, height = _check_size(width, height)
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, int(width))
    model.vis.global_.offheight = max(model.vis.global_.offheight, int(height))
    scene_shadow = model.vis.quality.shadowsize
    model.vis.quality.shadowsize = shadow_size(model, width, height)
    try:
        return mujoco.Renderer(model, height=height, width=width)
    finally:
        model.vis.quality.shadowsize = scene_shadow


def renderer_for(sim: PepperSimulator, width: int, height: int) -> mujoco.Renderer:
    """The simulator's cached renderer of this size (made on first use)."""
    key = _check_size(width, height)
    if key not in sim.renderers:
        sim.renderers[key] = make_renderer(sim.model, width, height)
    return sim.renderers[key]


def frame_times(duration: float, fps: float) -> np.ndarray:
    """Times 0, 1/fps, ... up to ``duration`` (s) inclusive."""
    if not (np.isfinite(fps) and fps > 0):
        raise RenderError(f"field 'fps': must be a positive number, got {fps!r}")
    return np.arange(int(np.floor(duration * fps + 1e-9)) + 1) / fps


def render_replay(sim: PepperSimulator, result: ReplayResult, camera: str = "front", width: int = 640,
                  height: int = 480, fps: float | None = None) -> list[np.ndarray]:
    """(height, width, 3) uint8 frames of a replay, at the motion's fps or at ``fps``.

    Each video frame shows the simulated state of the physics step nearest to its time. The
    renderer is cached on ``sim`` per size.
    """
    fps = result.fps if fps is None else float(fps)
    if result.qpos.shape[1] != sim.model.nq:
        raise RenderError(f"field 'result': qpos has {result.qpos.shape[1]} values, the model {sim.model.nq}")
    cid = camera_id(sim.model, camera)
    times = frame_times(result.duration, fps)
    steps = np.minimum(np.rint(times / result.step_dt).astype(int), len(result.qpos) - 1)
    renderer = renderer_for(sim, width, height)
    data = mujoco.MjData(sim.model)
    frames = []
    for step in steps:
        data.qpos[:] = result.qpos[step]
        mujoco.mj_kinematics(sim.model, data)
        mujoco.mj_camlight(sim.model, data)
        renderer.update_scene(data, camera=cid)
        frames.append(renderer.render())
    return frames


def _even(frame: np.ndarray) -> np.ndarray:
    """Pad odd heights/widths by repeating the last row/column (H.264 4:2:0 needs even sizes)."""
    h, w = frame.shape[:2]
    return np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge") if h % 2 or w % 2 else frame


def check_video_path(path: str | os.PathLike[str]) -> Path:
    """``path`` as a Path if its suffix is a supported video format, else RenderError."""
    path = Path(path)
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise RenderError(f"{path}: video suffix must be one of {VIDEO_SUFFIXES}, got {path.suffix!r}")
    return path


def write_video(path: str | os.PathLike[str], frames: list[np.ndarray], fps: float) -> Path:
    """Write (H, W, 3) uint8 frames as mp4 (H.264; odd sizes padded by one pixel) or gif, atomically."""
    path = check_video_path(path)
    suffix = path.suffix.lower()
    if not (np.isfinite(fps) and fps > 0):
        raise RenderError(f"{path}: field 'fps': must be a positive number, got {fps!r}")
    if not frames:
        raise RenderError(f"{path}: field 'frames': no frames to write")
    stack = np.stack([np.asarray(f) for f in frames])
    if stack.dtype != np.uint8 or stack.ndim != 4 or stack.shape[3] != 3:
        raise RenderError(f"{path}: field 'frames': must be uint8 (H, W, 3) images, "
                          f"got {stack.dtype} {stack.shape[1:]}")
    if suffix == ".mp4":
        stack = np.stack([_even(f) for f in stack])
        return atomic_write(path, lambda f: iio.imwrite(f, stack, extension=".mp4", plugin="FFMPEG", fps=float(fps),
                                                        macro_block_size=1))
    return atomic_write(path, lambda f: iio.imwrite(f, stack, extension=".gif", duration=1000.0 / fps, loop=0))
