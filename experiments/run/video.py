"""Teaching videos, three panels in step: a demonstration, the robot performing its reconstruction, a new sample."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np

from experiments.errors import ExperimentError
from experiments.run.config import VIDEO_TAG, RunConfig, derive_seed
from experiments.run.state import MotorRange
from pepper_sim.files.pose_angles import DEFAULT_REPRESENTATION, frontal_picture
from pepper_sim.sim.render import draw_caption
from pepper_sim.sim.simulator import PepperSimulator

PANELS = ("demonstration (mirrored)", "robot: its reconstruction", "robot: a new sample")

# Stick figure of a recorded demonstration (pixels on a 320 x 240 canvas, image y down).
_CANVAS = (240, 320)
_NECK, _SHOULDER_DX, _UPPER, _FORE = (160, 122), 40, 50, 45  # room for the arms straight up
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


def stick_figure_clip(planar_deg: np.ndarray, arm_up: np.ndarray | None, representation: str = DEFAULT_REPRESENTATION,
                      hand_open: np.ndarray | None = None) -> list[np.ndarray]:
    """Frames of a person performing recorded planar angles, as the camera saw them (for videos of real data).

    The robot-left columns are the person's right arm, which faces the camera on the image's left. Frontal angles
    name the picture (`pepper_sim.files.pose_angles.frontal_picture`); the dataset's need the arm-up flags.
    ``hand_open`` (T, 2): a filled disc at an open hand's wrist, a ring at a closed one's.
    """
    frames = []
    up = np.zeros((len(planar_deg), 2), bool) if arm_up is None else np.asarray(arm_up, bool)
    hands = None if hand_open is None else np.asarray(hand_open, bool)
    picture = frontal_picture(planar_deg, _UPPER, _FORE) if representation == "frontal" else None
    neck = np.array(_NECK, float)
    for t, (angles, flags) in enumerate(zip(np.asarray(planar_deg, float), up, strict=True)):
        img = np.full((*_CANVAS, 3), 255, np.uint8)
        cv2.circle(img, (int(neck[0]), int(neck[1] - 30)), 20, _BODY_COLOR, 2, cv2.LINE_AA)
        torso = neck + np.array([[-_SHOULDER_DX, 0], [_SHOULDER_DX, 0], [25, 110], [-25, 110]])
        cv2.polylines(img, [torso.astype(np.int32)], True, _BODY_COLOR, 2, cv2.LINE_AA)
        for side, mirror in ((0, 1.0), (1, -1.0)):
            shoulder = neck + np.array([-mirror * _SHOULDER_DX, 0.0])
            if picture is None:
                elbow, wrist = _arm(mirror * angles[2 * side], angles[2 * side + 1], bool(flags[side]), mirror)
            else:  # outward x, up y -> image: outward is image-left for the robot-left columns
                elbow, wrist = picture[t, side] * [-mirror, -1.0]
            points = np.array([shoulder, shoulder + elbow, shoulder + wrist], np.int32)
            cv2.polylines(img, [points], False, _LIMB_COLOR, 4, cv2.LINE_AA)
            if hands is not None:
                cv2.circle(img, tuple(int(v) for v in points[2]), 7, _LIMB_COLOR, -1 if hands[t, side] else 2,
                           cv2.LINE_AA)
        frames.append(img)
    return frames


def _fit(frame: np.ndarray, width: int, height: int) -> np.ndarray:
    """Resize an RGB uint8 frame to (height, width, 3), letterboxed on white to keep its aspect."""
    if frame.ndim != 3 or frame.shape[2] != 3:
        raise ExperimentError(f"video frame: shape must be (H, W, 3), got {frame.shape}")
    h, w = frame.shape[:2]
    scale = min(width / w, height / h)
    nw, nh = max(1, round(w * scale)), max(1, round(h * scale))
    resized = cv2.resize(np.ascontiguousarray(frame, dtype=np.uint8), (nw, nh), interpolation=cv2.INTER_AREA)
    out = np.full((height, width, 3), 255, dtype=np.uint8)
    top, left = (height - nh) // 2, (width - nw) // 2
    out[top:top + nh, left:left + nw] = resized
    return out


def side_by_side(clips: list[list[np.ndarray]], width: int, height: int, captions: list[str]) -> list[np.ndarray]:
    """Frames (height, len(clips) * width, 3): the clips left to right, captioned; a shorter clip holds its last
    frame, so the result has the longest clip's length."""
    if not clips or any(not clip for clip in clips) or len(captions) != len(clips):
        raise ExperimentError(f"side_by_side: every clip needs frames and a caption, got {[len(c) for c in clips]} "
                         f"and {len(captions)} captions")
    return [np.concatenate([draw_caption(_fit(clip[min(i, len(clip) - 1)], width, height), caption)
                            for clip, caption in zip(clips, captions, strict=True)], axis=1)
            for i in range(max(len(c) for c in clips))]


def _performed(sim: PepperSimulator, planar: np.ndarray, flags: np.ndarray | None, judge: Any, label: str,
               cfg: RunConfig, motors: MotorRange) -> list[np.ndarray]:
    """The robot performing ``planar`` (retargeted, through the safety layer), from its first frame on; shadows
    and multisampling are left out (together they would cost the software renderer three times the picture)."""
    from pepper_sim.sim.render import iter_replay_frames

    joints, hands = judge.targets(label, planar, flags, cfg.retarget)
    result = sim.replay(joints, fps=judge.fps, hands=hands)
    motors.add(result.commanded_rad)
    return list(iter_replay_frames(sim, result, "front", cfg.video_width, cfg.video_height,
                                   start_s=result.lead_in_s, shadows=False, antialias=False))


def class_video_frames(cfg: RunConfig, label: str, learner: Any, first_demo: Any, clip: list[np.ndarray],
                       judge: Any, sim: PepperSimulator,
                       motors: MotorRange) -> tuple[list[np.ndarray], dict[str, Any]]:
    """The frames of RUN/videos/<label>.mp4 and its report entry: three panels in step, the class's first
    demonstration ``first_demo`` (Motions of one sequence; ``clip`` its camera frames) | the robot performing the
    learner's reconstruction of it | the robot performing a new sample of the class (the learner's channels
    through ``judge``, `experiments.run.judge.Judge`).

    Both robot panels start at the action's first frame (the lead-in from home is left out), so frame i of every
    panel is time i / fps; their commands join ``motors``.
    """
    channels = judge.channels
    rx, rlengths = learner.reconstruct([channels.encode(first_demo, 0)], label)
    x, lengths = learner.sample(label, 1, derive_seed(cfg.seed, VIDEO_TAG, cfg.classes.index(label)),
                                temperature=cfg.temperature)
    panels = []
    for units, n in ((rx, int(rlengths[0])), (x, int(lengths[0]))):
        deg, flags = channels.decode(units[:, :n])
        panels.append(_performed(sim, deg[0], None if flags is None else flags[0], judge, label, cfg, motors))
    reconstruction, sample = panels
    # Pepper imitates like a mirror (its left arm does what the person's right arm did). Seen from the camera in
    # front of the robot, that arm is on the image's right, while Pepper's camera saw the person's right arm on
    # the left: the demonstrator is shown mirrored so that both moving arms are on the same side.
    demo = [np.ascontiguousarray(f[:, ::-1]) for f in clip]
    frames = side_by_side([demo, reconstruction, sample], cfg.video_width, cfg.video_height, list(PANELS))
    entry = {"path": f"videos/{label}.mp4", "frames": len(frames), "demo_frames": len(demo),
             "reconstruction_frames": len(reconstruction), "sample_frames": len(sample), "panels": list(PANELS),
             "width": len(PANELS) * cfg.video_width, "height": cfg.video_height}
    return frames, entry


def write_class_videos(run_dir: Path, cfg: RunConfig, learner: Any, source: Any, judge: Any,
                       sim: PepperSimulator, motors: MotorRange) -> dict[str, dict[str, Any]]:
    """RUN/videos/<label>.mp4 of every class (`class_video_frames`, demonstrations from ``source``); each is encoded
    by a thread of its own while the next one is rendered. Returns the report entries per class."""
    from concurrent.futures import ThreadPoolExecutor

    from pepper_sim.files.atomic_io import path_inside
    from pepper_sim.sim.render import write_video

    videos = {}
    with ThreadPoolExecutor(max_workers=len(cfg.classes)) as pool:
        jobs = []
        for label in cfg.classes:
            frames, videos[label] = class_video_frames(cfg, label, learner, source.demo(label, 0), source.clip(label),
                                                       judge, sim, motors)
            jobs.append(pool.submit(write_video, path_inside(run_dir, videos[label]["path"]), frames, judge.fps))
        for job in jobs:
            job.result()
    return videos
