"""2D body keypoints -> the ICDL 2022 dataset's 8 columns (formulas of the dataset README).

Keypoint indices 1..7 are the same in OpenPose's COCO-18 and BODY_25 orders: 1 neck,
2 right shoulder, 3 right elbow, 4 right wrist, 5 left shoulder, 6 left elbow, 7 left wrist
(the person's sides; the person faces the camera, so the robot-left columns use the person's right
arm, as in the dataset). Image y grows downwards.

Missing keypoints (confidence 0) are **interpolated**: each keypoint's x and y are linearly
interpolated over time from the frames where it was detected (held constant before the first and
after the last detection). A keypoint that is never detected in the sequence raises
``KeypointError``. The dataset itself set the raw angle to 0 instead, which turns one
dropped detection into a 90-180 degree spike; interpolation keeps the features honest.

**Two representations of the same keypoints.** ``keypoints_to_columns`` gives the dataset's columns (the
ICDL 2022 data, the paper's learner and ``reproduce`` use them unchanged); ``keypoints_to_frontal`` gives the
*frontal* representation, which expresses every frontal-plane arm pose (`REPRESENTATIONS`):

- the dataset's shoulder is ``angle(neck, shoulder, elbow) - 90``. With the upper arm's image direction at the
  signed angle ``theta`` from straight down (positive outward), the neck lies inward along the horizontal, so
  ``angle = acos(-sin theta) = 90 + asin(sin theta)`` and the column is ``asin(sin theta)``: ``theta`` folded
  into [-90, 90]. An arm hanging (0) and one raised overhead (180) both read 0; 135 and 45 agree too.
  The frontal shoulder is ``theta`` itself, ``atan2(outward x, down y)`` of elbow - shoulder, over the full
  circle (-180, 180]: 0 hanging, 90 horizontal outward, 180 straight up, negative across the body (the
  dataset's convention continued past horizontal; equal to the dataset's whenever the elbow is not above the
  shoulder). The cut at +-180 is the arm straight up and slightly across the head.
- the dataset's elbow is ``180 - angle(shoulder, elbow, wrist)``, the unsigned bend: it says how far the
  forearm turns away from the upper arm's line but not to which side. With the forearm's direction ``phi``
  measured like ``theta``, the frontal elbow is the signed bend ``wrap(phi - theta)`` in (-180, 180]:
  positive when the forearm turns the way raising the arm turns (outward, then up, then over the head:
  the demonstrator's ``forearm: raised``), negative the other way (``lowered``: in front of the body for a
  hanging arm). Its magnitude is the dataset's bend; the sign is the forearm's direction relative to the
  upper arm, frame by frame. Wrist above elbow (columns 4-5) then follows: ``cos(phi) <= 0``.
- both columns keep the dataset's side signs: the robot-left columns (0, 1: the person's right arm) are
  ``(theta, -bend)``, the robot-right ones (2, 3) ``(-theta, bend)``. So a forearm folded the ``raised``
  way reads exactly as in the dataset, and a class whose elbows stay below the shoulders with ``raised``
  forearms (wave, dance, fly) has the same numbers in both representations.

Two angles per arm with the side signs fix the picture: elbow = shoulder + upper arm * d(theta), wrist =
elbow + forearm * d(theta + bend) (``frontal_picture``).
"""

from __future__ import annotations

import numpy as np

from pepper_sim.errors import PepperSimError

LAYOUTS = {"coco18": 18, "body25": 25}
NECK, R_SHOULDER, R_ELBOW, R_WRIST, L_SHOULDER, L_ELBOW, L_WRIST = 1, 2, 3, 4, 5, 6, 7
USED_KEYPOINTS = (NECK, R_SHOULDER, R_ELBOW, R_WRIST, L_SHOULDER, L_ELBOW, L_WRIST)
KEYPOINT_NAMES = {1: "neck", 2: "right shoulder", 3: "right elbow", 4: "right wrist",
                  5: "left shoulder", 6: "left elbow", 7: "left wrist"}
COLUMNS = ("LShoulderRoll", "LElbowRoll", "RShoulderRoll", "RElbowRoll",
           "LArmDirection", "RArmDirection", "LHandOpen", "RHandOpen")
HAND_TIPS = (4, 8, 12, 16, 20)  # OpenPose hand model: fingertips
HAND_KNUCKLES = (5, 9, 13, 17)  # and the finger bases (MCP joints); 0 is the wrist
HAND_OPEN_RATIO = 1.5  # open when fingertips are this much farther from the wrist than the knuckles
STRAIGHT_DEG = 10.0  # a bend below this has no forearm side worth judging: it counts as turned the raised way
REPRESENTATIONS = ("dataset", "frontal")  # the ICDL 2022 columns; full-circle shoulders and signed elbows
DEFAULT_REPRESENTATION = REPRESENTATIONS[0]  # what a motion file without the field holds: the paper's columns
SIDE_SIGNS = np.array([1.0, -1.0, -1.0, 1.0])  # frontal columns = SIDE_SIGNS * (theta_R, bend_R, theta_L, bend_L)


class KeypointError(PepperSimError):
    """Keypoint arrays have the wrong shape, layout or content (the OpenPose importer adds the folder to it)."""


def interior_angle(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Angle a-b-c at b in degrees, in [0, 180], between the image vectors b->a and b->c ((..., 2) each)."""
    u, v = a - b, c - b
    cross = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    dot = u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1]
    return np.degrees(np.abs(np.arctan2(cross, dot)))


def fill_missing(points: np.ndarray, confidence: np.ndarray, *, names: dict[int, str] | None = None,
                 indices: tuple[int, ...] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Interpolate (T, K, 2) points over time where confidence <= 0; returns (filled, missing (T, K) bool).

    Only the keypoints in ``indices`` (default all) must be detected at least once.
    """
    t, k, _ = points.shape
    missing = ~(confidence > 0)
    filled = points.astype(np.float64, copy=True)
    frames = np.arange(t)
    for j in range(k) if indices is None else indices:
        seen = ~missing[:, j]
        if not seen.any():
            name = (names or {}).get(j, f"keypoint {j}")
            raise KeypointError(f"field 'keypoints': {name} (index {j}) is missing in all {t} frames")
        if seen.all():
            continue
        for d in range(2):
            filled[:, j, d] = np.interp(frames, frames[seen], points[seen, j, d])
    return filled, missing


def _check(keypoints: np.ndarray, layout: str) -> np.ndarray:
    if layout not in LAYOUTS:
        raise KeypointError(f"field 'layout': {layout!r} is not one of {sorted(LAYOUTS)}")
    kp = np.asarray(keypoints)
    if kp.dtype.kind not in "fiu":
        raise KeypointError(f"field 'keypoints': non-numeric dtype {kp.dtype}")
    if kp.ndim != 3 or kp.shape[1] != LAYOUTS[layout] or kp.shape[2] != 3:
        raise KeypointError(f"field 'keypoints': shape must be (T, {LAYOUTS[layout]}, 3) for {layout}, got {kp.shape}")
    if kp.shape[0] == 0:
        raise KeypointError("field 'keypoints': empty sequence (T=0)")
    if not np.isfinite(kp).all():
        frame = int(np.argwhere(~np.isfinite(kp))[0, 0])
        raise KeypointError(f"field 'keypoints': non-finite value at frame {frame}")
    return kp.astype(np.float64)


def hand_open(hand: np.ndarray) -> np.ndarray:
    """(T, 21, 3) OpenPose hand keypoints -> (T,) bool open; frames without the needed points count as closed."""
    hand = np.asarray(hand, dtype=np.float64)
    if hand.ndim != 3 or hand.shape[1:] != (21, 3):
        raise KeypointError(f"field 'hand_keypoints': shape must be (T, 21, 3), got {hand.shape}")
    xy, conf = hand[..., :2], hand[..., 2]
    wrist = xy[:, :1]
    tips = np.linalg.norm(xy[:, HAND_TIPS] - wrist, axis=2).mean(axis=1)
    knuckles = np.linalg.norm(xy[:, HAND_KNUCKLES] - wrist, axis=2).mean(axis=1)
    needed = (conf[:, (0, *HAND_TIPS, *HAND_KNUCKLES)] > 0).all(axis=1)
    return needed & (tips > HAND_OPEN_RATIO * knuckles)


# The 4 angles of the columns, all at once: keypoints (a, b, c) of the angle at b, the column it goes to and
# how: column = sign * (angle - offset) (columns 0, 2: the shoulder angle from vertical, signed by side;
# 1, 3: 180 - the elbow's interior angle, signed by side).
ANGLE_KEYPOINTS = np.array([(NECK, R_SHOULDER, R_ELBOW), (NECK, L_SHOULDER, L_ELBOW),
                            (R_SHOULDER, R_ELBOW, R_WRIST), (L_SHOULDER, L_ELBOW, L_WRIST)])
ANGLE_COLUMNS, ANGLE_OFFSETS = [0, 2, 1, 3], np.array([90.0, 90.0, 180.0, 180.0])
ANGLE_SIGNS = np.array([1.0, -1.0, 1.0, -1.0])


def arm_columns(xy: np.ndarray) -> np.ndarray:
    """(T, K >= 8, 2) image points, every one of ``USED_KEYPOINTS`` present -> (T, 8) columns, hands 0."""
    corners = xy[:, ANGLE_KEYPOINTS]  # (T, 4, 3, 2)
    out = np.zeros((xy.shape[0], 8), dtype=np.float64)
    angles = interior_angle(corners[:, :, 0], corners[:, :, 1], corners[:, :, 2])
    out[:, ANGLE_COLUMNS] = (angles - ANGLE_OFFSETS) * ANGLE_SIGNS
    out[:, 4:6] = np.where(xy[:, [R_WRIST, L_WRIST], 1] <= xy[:, [R_ELBOW, L_ELBOW], 1], 100.0, 0.0)
    return out


def wrap_deg(angle: np.ndarray) -> np.ndarray:
    """Degrees wrapped into (-180, 180]."""
    return 180.0 - np.mod(180.0 - np.asarray(angle, dtype=np.float64), 360.0)


def frontal_columns(xy: np.ndarray) -> np.ndarray:
    """(T, K >= 8, 2) image points, every one of ``USED_KEYPOINTS`` present -> (T, 8) frontal columns, hands 0.

    Columns 0-3: full-circle shoulders and signed elbows (module docstring); 4-5: wrist above elbow, as in the
    dataset.
    """
    out = np.zeros((xy.shape[0], 8), dtype=np.float64)
    for k, (shoulder, elbow, wrist, outward) in enumerate(((R_SHOULDER, R_ELBOW, R_WRIST, -1.0),
                                                           (L_SHOULDER, L_ELBOW, L_WRIST, 1.0))):
        upper, fore = xy[:, elbow] - xy[:, shoulder], xy[:, wrist] - xy[:, elbow]
        theta = wrap_deg(np.degrees(np.arctan2(outward * upper[:, 0], upper[:, 1])))
        phi = np.degrees(np.arctan2(outward * fore[:, 0], fore[:, 1]))
        out[:, 2 * k] = theta
        out[:, 2 * k + 1] = wrap_deg(phi - theta)
    out[:, :4] *= SIDE_SIGNS
    out[:, 4:6] = np.where(xy[:, [R_WRIST, L_WRIST], 1] <= xy[:, [R_ELBOW, L_ELBOW], 1], 100.0, 0.0)
    return out


def frontal_picture(angles_deg: np.ndarray, upper: float = 1.0, forearm: float = 1.0) -> np.ndarray:
    """(..., 4) frontal columns -> (..., 2, 2, 2) elbow and wrist of the robot-left, robot-right arm, relative to
    its shoulder (x outward, y up; limb lengths ``upper`` and ``forearm``): the picture the columns describe."""
    a = np.radians(np.asarray(angles_deg, dtype=np.float64) * SIDE_SIGNS)
    theta, phi = a[..., [0, 2]], a[..., [0, 2]] + a[..., [1, 3]]
    out = np.empty((*a.shape[:-1], 2, 2, 2))
    out[..., 0, 0], out[..., 0, 1] = upper * np.sin(theta), -upper * np.cos(theta)
    out[..., 1, 0] = out[..., 0, 0] + forearm * np.sin(phi)
    out[..., 1, 1] = out[..., 0, 1] - forearm * np.cos(phi)
    return out


def picture_error_pct(asked_deg: np.ndarray, shown_deg: np.ndarray) -> np.ndarray:
    """(T, 4) frontal columns asked for and (T, 4) shown -> (T,) the larger distance of an elbow or a wrist of the two
    pictures over both arms, limbs of unit length, in % of the arm's length (2): a forearm shown up where it was
    asked down is off by up to 100 % even where the unsigned planar angles agree."""
    gap = np.linalg.norm(frontal_picture(asked_deg) - frontal_picture(shown_deg), axis=-1)  # (T, arm, point)
    return 100.0 * gap.max(axis=(-2, -1)) / 2.0


def picture_summary_pct(errors: list[np.ndarray], miss_pct: float = 10.0) -> dict[str, float]:
    """Median and p95 over all frames of `picture_error_pct` arrays, and the share of frames beyond ``miss_pct``."""
    frames = np.concatenate(errors)
    return {"median_pct": float(np.median(frames)), "p95_pct": float(np.percentile(frames, 95)),
            "miss_share": float(np.mean(frames > miss_pct))}


def frontal_to_dataset(angles_deg: np.ndarray) -> np.ndarray:
    """(..., 4) frontal columns -> the dataset's 4 columns of the same picture (shoulders folded, elbows unsigned)."""
    a = np.asarray(angles_deg, dtype=np.float64) * SIDE_SIGNS
    out = np.empty_like(a)
    out[..., [0, 2]] = np.degrees(np.arcsin(np.sin(np.radians(a[..., [0, 2]]))))
    out[..., [1, 3]] = np.abs(a[..., [1, 3]])
    return out * SIDE_SIGNS


def split_forearm(angles_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(..., 4) frontal columns -> the same with unsigned elbows (the dataset's side signs) and (..., 2) bool: the
    forearm turned the ``raised`` way (signed bend >= 0) per arm; `join_forearm` is the inverse."""
    a = np.asarray(angles_deg, dtype=np.float64)
    signs = SIDE_SIGNS[[1, 3]]
    out = a.copy()
    out[..., [1, 3]] = signs * np.abs(a[..., [1, 3]])
    return out, a[..., [1, 3]] * signs >= 0.0


def forearm_raised(angles_deg: np.ndarray) -> np.ndarray:
    """(..., 4) frontal columns -> (..., 2) bool: the forearm turned the ``raised`` way, or (nearly) straight (its
    bend below `STRAIGHT_DEG`, where the side is noise: a robot's arm never looks perfectly straight)."""
    signed = np.asarray(angles_deg, dtype=np.float64)[..., [1, 3]] * SIDE_SIGNS[[1, 3]]
    return (signed >= 0.0) | (np.abs(signed) < STRAIGHT_DEG)


def join_forearm(angles_deg: np.ndarray, raised: np.ndarray) -> np.ndarray:
    """(..., 4) columns (elbow signs ignored) and (..., 2) bool forearm sides -> (..., 4) frontal columns."""
    out = np.asarray(angles_deg, dtype=np.float64).copy()
    out[..., [1, 3]] = SIDE_SIGNS[[1, 3]] * np.abs(out[..., [1, 3]]) * np.where(raised, 1.0, -1.0)
    return out


def wrist_above_elbow(angles_deg: np.ndarray) -> np.ndarray:
    """(..., 4) frontal columns -> (..., 2) bool: the wrist level with or above the elbow (the dataset's flag)."""
    a = np.radians(np.asarray(angles_deg, dtype=np.float64) * SIDE_SIGNS)
    return np.cos(a[..., [0, 2]] + a[..., [1, 3]]) <= 1e-9


def keypoints_to_columns(keypoints: np.ndarray, layout: str = "coco18",
                         hands: np.ndarray | None = None, representation: str = DEFAULT_REPRESENTATION) -> np.ndarray:
    """(T, K, 3) keypoints (x, y, confidence) -> (T, 8) columns of ``representation`` (module docstring).

    ``hands`` (T, 2, 21, 3) are the person's (right, left) hand keypoints; without them the hand
    columns 6-7 are 0 (closed / unknown).
    """
    if representation not in REPRESENTATIONS:
        raise KeypointError(f"field 'representation': {representation!r} is not one of {list(REPRESENTATIONS)}")
    kp = _check(keypoints, layout)
    xy, _ = fill_missing(kp[..., :2], kp[..., 2], names=KEYPOINT_NAMES, indices=USED_KEYPOINTS)
    out = arm_columns(xy) if representation == "dataset" else frontal_columns(xy)
    if hands is not None:
        hands = np.asarray(hands)
        if hands.ndim != 4 or hands.shape[:2] != (kp.shape[0], 2):
            raise KeypointError(f"field 'hands': shape must be ({kp.shape[0]}, 2, 21, 3), got {hands.shape}")
        out[:, 6] = np.where(hand_open(hands[:, 0]), 100.0, 0.0)
        out[:, 7] = np.where(hand_open(hands[:, 1]), 100.0, 0.0)
    return out
