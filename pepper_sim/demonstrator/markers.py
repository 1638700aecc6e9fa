"""Find the figure's joint markers in RGB frames with OpenCV and turn them into OpenPose-style keypoints.

Each marker has a unique flat colour (`skeleton.MARKERS`). Per frame and marker, the pixels within
`COLOUR_TOLERANCE` of the colour are segmented with ``cv2.inRange``; the blob's area against the
marker's full area (the 90th percentile of its areas over the sequence, so no ground truth is used)
gives the visible fraction:

- fully visible: the centre is the blob's centroid (``cv2.moments``);
- partly hidden (an arm crossing the body or the other arm): the centre is that of the blob's
  minimum enclosing circle, which is exact while more than half of the disc shows (checked by the
  circle keeping the marker's full radius); the confidence is the visible fraction;
- mostly hidden (below `MIN_VISIBLE`): confidence 0, and `pose_angles` interpolates it over time;
  a hidden wrist whose elbow and palm are seen is put back on the elbow-palm line instead (the
  palm marker lies on the forearm's axis, `skeleton.PALM` beyond the wrist).
"""

from __future__ import annotations

import cv2
import numpy as np

from pepper_sim.demonstrator.skeleton import FOREARM, MARKERS, PALM

COLOUR_TOLERANCE = 40  # per channel, 0..255 (rendered marker colours are exact; this absorbs codec noise)
FULL_VISIBLE = 0.9  # visible fraction above which the centroid is used
MIN_VISIBLE = 0.35  # visible fraction below which the marker counts as not detected
CIRCLE_RADIUS = 0.9  # a partly hidden marker counts only if its enclosing circle keeps this share of the full radius
HAND_TIPS = (4, 8, 12, 16, 20)  # OpenPose hand model indices filled from the fingertip marker
HAND_KNUCKLES = (5, 9, 13, 17)  # and from the palm marker; 0 is the wrist
COCO18 = 18


def segment(frames: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(T, H, W, 3) RGB -> per marker of `MARKERS` (in order): areas (T, M), centroids (T, M, 2) and minimum
    enclosing circles (T, M, 3: x, y, radius), in pixels (x right, y down); NaN where the marker has no pixel."""
    t, m = len(frames), len(MARKERS)
    areas = np.zeros((t, m))
    centroids = np.full((t, m, 2), np.nan)
    circles = np.full((t, m, 3), np.nan)
    bounds = [(np.clip(np.array(rgb) - COLOUR_TOLERANCE, 0, 255).astype(np.uint8),
               np.clip(np.array(rgb) + COLOUR_TOLERANCE, 0, 255).astype(np.uint8))
              for _, _, rgb in MARKERS.values()]
    for i, frame in enumerate(frames):
        for j, (lo, hi) in enumerate(bounds):
            mask = cv2.inRange(frame, lo, hi)
            mom = cv2.moments(mask, binaryImage=True)
            if mom["m00"] == 0:
                continue
            areas[i, j] = mom["m00"]
            centroids[i, j] = (mom["m10"] / mom["m00"], mom["m01"] / mom["m00"])
            (cx, cy), radius = cv2.minEnclosingCircle(cv2.findNonZero(mask))
            circles[i, j] = (cx, cy, radius)
    return areas, centroids, circles


def locate(areas: np.ndarray, centroids: np.ndarray, circles: np.ndarray) -> np.ndarray:
    """Segmentation results -> (T, M, 3) marker centres (x, y) and confidence (visible fraction, or 0)."""
    seen = np.where(areas > 0, areas, np.nan)
    full = np.nanpercentile(seen, 90, axis=0) if np.isfinite(seen).any() else np.ones(areas.shape[1])
    full = np.where(np.isfinite(full), full, 1.0)
    visible = np.clip(areas / full[None, :], 0.0, 1.0)
    xy = np.where((visible >= FULL_VISIBLE)[..., None], centroids, circles[..., :2])
    whole_circle = circles[..., 2] >= CIRCLE_RADIUS * np.sqrt(full / np.pi)[None, :]
    conf = np.where((visible >= FULL_VISIBLE) | ((visible >= MIN_VISIBLE) & whole_circle), visible, 0.0)
    xy = np.where(conf[..., None] > 0, xy, 0.0)
    return np.concatenate([xy, conf[..., None]], axis=2)


def recover_wrists(markers: np.ndarray) -> np.ndarray:
    """Fill hidden wrists from the elbow and palm markers where both are seen (a copy; see module docstring)."""
    out = markers.copy()
    names = list(MARKERS)
    for side in ("r", "l"):
        w, e, p = (names.index(f"{side}_{part}") for part in ("wrist", "elbow", "palm"))
        fill = (out[:, w, 2] == 0) & (out[:, e, 2] > 0) & (out[:, p, 2] > 0)
        ratio = FOREARM / (FOREARM + PALM)
        out[fill, w, :2] = out[fill, e, :2] + ratio * (out[fill, p, :2] - out[fill, e, :2])
        out[fill, w, 2] = np.minimum(out[fill, e, 2], out[fill, p, 2])
    return out


def to_openpose(markers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, M, 3) located markers -> COCO-18 body keypoints (T, 18, 3) and hands (T, 2, 21, 3) (right, left)."""
    t = len(markers)
    body = np.zeros((t, COCO18, 3))
    hands = np.zeros((t, 2, 21, 3))
    for j, (part, index, _) in enumerate(MARKERS.values()):
        if part == "body":
            body[:, index] = markers[:, j]
        else:
            hand = hands[:, 0 if part == "r_hand" else 1]
            hand[:, list(HAND_KNUCKLES if index == 0 else HAND_TIPS)] = markers[:, j, None]
    hands[:, 0, 0] = body[:, 4]  # the hand model's wrist is the body's wrist
    hands[:, 1, 0] = body[:, 7]
    return body, hands


def detect(frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, H, W, 3) RGB frames of one demonstration -> body (T, 18, 3) and hand (T, 2, 21, 3) keypoints."""
    return to_openpose(recover_wrists(locate(*segment(frames))))
