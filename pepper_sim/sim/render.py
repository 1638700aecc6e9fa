"""Offscreen rendering of replays and atomic video files (mp4 through imageio-ffmpeg, or gif).

Headless: ``pepper_sim`` sets ``MUJOCO_GL=egl`` when unset. Any resolution works: each renderer's offscreen
buffer is its image's size (the scene's ``visual/global offwidth/offheight`` are left as they are).
Cameras: ``front`` (the scene's camera looking at the robot from +x) or ``head`` (Pepper's
``CameraTop``); any other camera name of the model is accepted as is.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Generator, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import imageio.v3 as iio
import imageio_ffmpeg
import mujoco
import numpy as np

from pepper_sim.errors import PepperSimError

if TYPE_CHECKING:
    from pepper_sim.sim.simulator import PepperSimulator, ReplayResult

CAMERAS = {"front": "front", "head": "CameraTop"}
VIDEO_SUFFIXES = (".mp4", ".gif")
MAX_SIZE = 8192  # pixels per side
CAPTION_COLOR = (20, 20, 20)


def camera_id(model: mujoco.MjModel, camera: str) -> int:
    """Id of ``camera`` ("front", "head" or a camera name of the model)."""
    name = CAMERAS.get(camera, camera)
    cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
    if cid < 0:
        raise PepperSimError(f"field 'camera': {camera!r} is not one of {sorted(CAMERAS)} nor a camera of the model")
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
            raise PepperSimError(f"field '{name}': must be an integer in 1..{MAX_SIZE}, got {value!r}")
    return int(width), int(height)


def make_renderer(model: mujoco.MjModel, width: int, height: int, antialias: bool = True) -> mujoco.Renderer:
    """A ``mujoco.Renderer`` of any size; ``antialias=False`` leaves out the multisampling, which halves a software
    renderer's time per frame.

    Its offscreen buffer is the image's size, not the scene's ``offwidth`` x ``offheight`` (1920x1080): the same
    pixels with less memory to clear and resolve; the scene's settings are left as they were.
    """
    width, height = _check_size(width, height)
    scene = (model.vis.global_.offwidth, model.vis.global_.offheight, model.vis.quality.shadowsize,
             model.vis.quality.offsamples)
    model.vis.global_.offwidth, model.vis.global_.offheight = width, height
    model.vis.quality.shadowsize = shadow_size(model, width, height)
    model.vis.quality.offsamples = scene[3] if antialias else 0
    try:
        return mujoco.Renderer(model, height=height, width=width)
    finally:
        (model.vis.global_.offwidth, model.vis.global_.offheight, model.vis.quality.shadowsize,
         model.vis.quality.offsamples) = scene


def renderer_for(sim: PepperSimulator, width: int, height: int, antialias: bool = True) -> mujoco.Renderer:
    """The simulator's cached renderer of this size and quality (made on first use)."""
    key = (*_check_size(width, height), antialias)
    if key not in sim.renderers:
        sim.renderers[key] = make_renderer(sim.model, width, height, antialias)
    return sim.renderers[key]


def frame_times(duration: float, fps: float) -> np.ndarray:
    """Times 0, 1/fps, ... up to ``duration`` (s) inclusive."""
    if not (np.isfinite(fps) and fps > 0):
        raise PepperSimError(f"field 'fps': must be a positive number, got {fps!r}")
    return np.arange(int(np.floor(duration * fps + 1e-9)) + 1) / fps


def render_pose(renderer: mujoco.Renderer, data: mujoco.MjData, camera: int, qpos: np.ndarray,
                shadows: bool = True) -> np.ndarray:
    """One (height, width, 3) uint8 frame of the model in pose ``qpos`` seen by camera id ``camera``."""
    model = data.model
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    renderer.update_scene(data, camera=camera)
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = shadows
    return renderer.render()


def iter_replay_frames(sim: PepperSimulator, result: ReplayResult, camera: str = "front", width: int = 640,
                       height: int = 480, fps: float | None = None, start_s: float = 0.0,
                       shadows: bool = True, antialias: bool = True) -> Iterator[np.ndarray]:
    """(height, width, 3) uint8 frames of a replay from ``start_s`` on, at the motion's fps or at ``fps``, one by one.

    Each video frame shows the simulated state of the physics step nearest to its time; only the frames
    asked for are rendered. The renderer is cached on ``sim`` per size and quality. ``shadows=False`` leaves out
    shadows and reflections, which cost a software renderer more than the rest of the picture; ``antialias=False``
    the multisampling (`make_renderer`).
    """
    fps = result.fps if fps is None else float(fps)
    if result.qpos.shape[1] != sim.model.nq:
        raise PepperSimError(f"field 'result': qpos has {result.qpos.shape[1]} values, the model {sim.model.nq}")
    cid = camera_id(sim.model, camera)
    times = start_s + frame_times(max(result.duration - start_s, 0.0), fps)
    steps = np.minimum(np.rint(times / result.step_dt).astype(int), len(result.qpos) - 1)
    renderer = renderer_for(sim, width, height, antialias)
    data = mujoco.MjData(sim.model)
    for step in steps:
        yield render_pose(renderer, data, cid, result.qpos[step], shadows)


def render_replay(sim: PepperSimulator, result: ReplayResult, camera: str = "front", width: int = 640,
                  height: int = 480, fps: float | None = None) -> list[np.ndarray]:
    """All frames of `iter_replay_frames` (lead-in included) as a list."""
    return list(iter_replay_frames(sim, result, camera, width, height, fps))


def draw_caption(frame: np.ndarray, text: str, scale: float = 0.5) -> np.ndarray:
    """Write ``text`` on a white box in the frame's top-left corner (in place; returns the frame)."""
    (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
    cv2.rectangle(frame, (4, 4), (12 + tw, 12 + th), (255, 255, 255), cv2.FILLED)
    cv2.putText(frame, text, (8, 8 + th), cv2.FONT_HERSHEY_SIMPLEX, scale, CAPTION_COLOR, 1, cv2.LINE_AA)
    return frame


def _even(frame: np.ndarray) -> np.ndarray:
    """Pad odd heights/widths by repeating the last row/column (H.264 4:2:0 needs even sizes)."""
    h, w = frame.shape[:2]
    return np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge") if h % 2 or w % 2 else frame


def check_video_path(path: str | os.PathLike[str]) -> Path:
    """``path`` as a Path if its suffix is a supported video format, else PepperSimError."""
    path = Path(path)
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise PepperSimError(f"{path}: video suffix must be one of {VIDEO_SUFFIXES}, got {path.suffix!r}")
    return path


class VideoWriter:
    """Frames appended one at a time to an mp4 (streamed to ffmpeg, H.264) or a gif; memory stays bounded for mp4.

    The file is written under a temporary name beside ``path`` and renamed into place by `close`, so a reader
    never sees half a video; on an error inside ``with`` the temporary file is removed.
    """

    def __init__(self, path: str | os.PathLike[str], fps: float) -> None:
        self.path = check_video_path(path)
        if not (np.isfinite(fps) and fps > 0):
            raise PepperSimError(f"{self.path}: field 'fps': must be a positive number, got {fps!r}")
        self.fps, self.frames = float(fps), 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".tmp", dir=self.path.parent)
        os.close(fd)
        self._tmp = Path(tmp)
        self._encoder: Generator | None = None  # mp4: imageio-ffmpeg's frame sink, started by the first frame
        self._gif: list[np.ndarray] = []
        self._size: tuple[int, ...] | None = None

    def append(self, frame: np.ndarray) -> None:
        """Add one (H, W, 3) uint8 frame; every frame must have the first one's size."""
        frame = np.asarray(frame)
        if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
            raise PepperSimError(f"{self.path}: field 'frames': must be uint8 (H, W, 3) images, "
                                 f"got {frame.dtype} {frame.shape}")
        if self._size is None:
            self._size = frame.shape
        elif frame.shape != self._size:
            raise PepperSimError(f"{self.path}: field 'frames': frame {self.frames} is {frame.shape}, not {self._size}")
        if self.path.suffix.lower() == ".gif":
            self._gif.append(frame)
        else:
            frame = _even(frame)
            if self._encoder is None:
                self._encoder = imageio_ffmpeg.write_frames(str(self._tmp), (frame.shape[1], frame.shape[0]),
                                                            fps=self.fps, macro_block_size=1,
                                                            output_params=["-f", "mp4"])
                self._encoder.send(None)
            self._encoder.send(np.ascontiguousarray(frame))
        self.frames += 1

    def close(self) -> Path:
        """Finish the file and rename it into place; returns its path."""
        if self.frames == 0:
            self.abort()
            raise PepperSimError(f"{self.path}: field 'frames': no frames to write")
        if self._encoder is not None:
            self._encoder.close()
        else:
            iio.imwrite(self._tmp, np.stack(self._gif), extension=".gif", duration=1000.0 / self.fps, loop=0)
        with open(self._tmp, "rb") as f:
            os.fsync(f.fileno())
        os.chmod(self._tmp, 0o644)
        os.replace(self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Drop the temporary file."""
        if self._encoder is not None:
            self._encoder.close()
            self._encoder = None
        self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        if exc_type is not None:
            self.abort()


def write_replays_video(path: str | os.PathLike[str], sim: PepperSimulator, results: list[ReplayResult],
                        captions: list[str], camera: str = "front", width: int = 640, height: int = 480,
                        fps: float | None = None, done: Callable[[int], None] | None = None,
                        shadows: bool = True) -> Path:
    """One video of many replays, each from its first frame (lead-in left out) and captioned, streamed to the
    encoder frame by frame (memory does not grow with the number of replays); ``done(i)`` after replay i."""
    if len(captions) != len(results) or not results:
        raise PepperSimError(f"{path}: field 'captions': need one per replay ({len(results)}), got {len(captions)}")
    with VideoWriter(path, results[0].fps if fps is None else fps) as writer:
        for i, (result, caption) in enumerate(zip(results, captions, strict=True)):
            for frame in iter_replay_frames(sim, result, camera, width, height, writer.fps, start_s=result.lead_in_s,
                                            shadows=shadows):
                writer.append(draw_caption(frame, caption))
            if done is not None:
                done(i)
        return writer.close()


def write_video(path: str | os.PathLike[str], frames: list[np.ndarray], fps: float) -> Path:
    """Write (H, W, 3) uint8 frames as mp4 (H.264; odd sizes padded by one pixel) or gif, atomically."""
    with VideoWriter(path, fps) as writer:
        for frame in frames:
            writer.append(frame)
        return writer.close()
