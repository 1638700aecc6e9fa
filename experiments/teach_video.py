"""Side-by-side teaching videos: the demonstration on the left, the robot's generated action on the right."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import cv2
import numpy as np

from experiments.teach_sources import VIDEO_TAG, derive_seed

if TYPE_CHECKING:
    from experiments.teach import TeachSession
    from experiments.teach_state import MotorRange

_CAPTION_SCALE = 0.5
_CAPTION_COLOR = (20, 20, 20)
# Stick figure of a recorded demonstration (pixels on a 320 x 240 canvas, image y down).
_CANVAS = (240, 320)
_NECK, _SHOULDER_DX, _UPPER, _FORE = (160, 80), 40, 55, 50
_LIMB_COLOR, _BODY_COLOR = (200, 60, 40), (60, 60, 60)


def _rotate(v: np.ndarray, deg: float) -> np.ndarray:
    """Rotate an image vector by ``deg`` (positive turns down (0, 1) towards image-left (-1, 0))."""
    r = np.radians(deg)
    return np.array([v[0] * np.cos(r) - v[1] * np.sin(r), v[0] * np.sin(r) + v[1] * np.cos(r)])


def _arm(shoulder_deg: float, elbow_deg: float, up: bool, mirror: float) -> tuple[np.ndarray, np.ndarray]:
    """Elbow and wrist offsets of one arm from its shoulder, drawn on the image-left side, then mirrored."""
    upper = _rotate(np.array([0.0, 1.0]), shoulder_deg)
    bend = abs(elbow_deg)
    # The planar angles are unsigned: bend the forearm the way that puts the wrist above or below the elbow as flagged.
    fore = min((_rotate(upper, s * bend) for s in (1.0, -1.0)), key=lambda f: (f[1] < 0) != up)
    elbow = upper * _UPPER
    wrist = elbow + fore * _FORE
    return elbow * [mirror, 1.0], wrist * [mirror, 1.0]


def stick_figure_clip(planar_deg: np.ndarray, arm_up: np.ndarray | None) -> list[np.ndarray]:
    """Frames of a person performing recorded planar angles, as the camera saw them (for videos of real data).

    The robot-left columns are the person's right arm, which faces the camera on the image's left.
    """
    frames = []
    up = np.zeros((len(planar_deg), 2), bool) if arm_up is None else np.asarray(arm_up, bool)
    neck = np.array(_NECK, float)
    for angles, flags in zip(np.asarray(planar_deg, float), up, strict=True):
        img = np.full((*_CANVAS, 3), 255, np.uint8)
        cv2.circle(img, (int(neck[0]), int(neck[1] - 30)), 20, _BODY_COLOR, 2, cv2.LINE_AA)
        torso = neck + np.array([[-_SHOULDER_DX, 0], [_SHOULDER_DX, 0], [25, 110], [-25, 110]])
        cv2.polylines(img, [torso.astype(np.int32)], True, _BODY_COLOR, 2, cv2.LINE_AA)
        for side, mirror in ((0, 1.0), (1, -1.0)):
            shoulder = neck + np.array([-mirror * _SHOULDER_DX, 0.0])
            elbow, wrist = _arm(mirror * angles[2 * side], angles[2 * side + 1], bool(flags[side]), mirror)
            points = np.array([shoulder, shoulder + elbow, shoulder + wrist], np.int32)
            cv2.polylines(img, [points], False, _LIMB_COLOR, 4, cv2.LINE_AA)
        frames.append(img)
    return frames


def _fit(frame: np.ndarray, width: int, height: int) -> np.ndarray:
    """Resize an RGB uint8 frame to (height, width, 3), letterboxed on white to keep its aspect."""
    if frame.ndim != 3 or frame.shape[2] != 3:
        raise ValueError(f"video frame: shape must be (H, W, 3), got {frame.shape}")
    h, w = frame.shape[:2]
    scale = min(width / w, height / h)
    nw, nh = max(1, round(w * scale)), max(1, round(h * scale))
    resized = cv2.resize(np.ascontiguousarray(frame, dtype=np.uint8), (nw, nh), interpolation=cv2.INTER_AREA)
    out = np.full((height, width, 3), 255, dtype=np.uint8)
    top, left = (height - nh) // 2, (width - nw) // 2
    out[top:top + nh, left:left + nw] = resized
    return out


def side_by_side(left: list[np.ndarray], right: list[np.ndarray], width: int, height: int,
                 captions: tuple[str, str] = ("demonstrator", "robot")) -> list[np.ndarray]:
    """Frames (height, 2 * width, 3): left | right, captioned; the shorter clip holds its last frame.

    The result has max(len(left), len(right)) frames.
    """
    if not left or not right:
        raise ValueError(f"side_by_side: both clips need frames, got {len(left)} and {len(right)}")
    frames = []
    for i in range(max(len(left), len(right))):
        panels = []
        for clip, caption in zip((left, right), captions, strict=True):
            panel = _fit(clip[min(i, len(clip) - 1)], width, height)
            (tw, th), _ = cv2.getTextSize(caption, cv2.FONT_HERSHEY_SIMPLEX, _CAPTION_SCALE, 1)
            cv2.rectangle(panel, (4, 4), (12 + tw, 12 + th), (255, 255, 255), cv2.FILLED)
            cv2.putText(panel, caption, (8, 8 + th), cv2.FONT_HERSHEY_SIMPLEX, _CAPTION_SCALE, _CAPTION_COLOR, 1,
                        cv2.LINE_AA)
            panels.append(panel)
        frames.append(np.concatenate(panels, axis=1))
    return frames


def write_class_video(session: TeachSession, label: str, motors: MotorRange) -> dict[str, Any]:
    """RUN/videos/<label>.mp4: one demonstration of the class | one action the final model generates for it.

    The action is a seeded sample executed on the simulated Pepper through the safety layer (its commands
    join ``motors``), rendered from the front camera at the motion's frame rate.
    """
    from pepper_sim.execute import execute_planar
    from pepper_sim.render import render_replay, write_video
    from vae.data import denormalize

    cfg = session.cfg
    x, lengths = session.learner.sample(label, 1, derive_seed(cfg.seed, VIDEO_TAG, cfg.classes.index(label)))
    planar = denormalize(x)[0, : int(lengths[0])]
    result = execute_planar(planar, session.judge.arm_up[label], fps=session.judge.fps, sim=session.sim)
    motors.add(result.commanded_rad)
    robot = render_replay(session.sim, result, camera="front", width=cfg.video_width, height=cfg.video_height)
    # Pepper imitates like a mirror (its left arm does what the person's right arm did). Seen from the camera in
    # front of the robot, that arm is on the image's right, while Pepper's camera saw the person's right arm on
    # the left: the demonstrator is shown mirrored so that both moving arms are on the same side.
    demo = [np.ascontiguousarray(f[:, ::-1]) for f in session.source.clip(label)]
    frames = side_by_side(demo, robot, cfg.video_width, cfg.video_height, ("demonstrator (mirrored)", "robot"))
    rel = f"videos/{label}.mp4"
    write_video(session.run_dir / rel, frames, fps=session.judge.fps)
    return {"path": rel, "frames": len(frames), "demo_frames": len(demo), "robot_frames": len(robot),
            "width": 2 * cfg.video_width, "height": cfg.video_height}
