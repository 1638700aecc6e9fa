"""Find the figure's joint markers in RGB frames with OpenCV and turn them into OpenPose-style keypoints.

Each marker has a unique flat colour (`skeleton.MARKERS`) with channels in {0, 128, 255}. Every
pixel is classified at once (``cv2.LUT`` maps each channel within `COLOUR_TOLERANCE` of 0, 128 or
255 to a level; the three levels index the marker table), so one pass segments all markers. A
marker's area against its full area (the 90th percentile of its areas over the sequence, so no
ground truth is used) gives the visible fraction:

- fully visible: the centre is the mean of the marker's pixels;
- partly hidden (an arm crossing the body or the other arm): the centre is that of the blob's
  minimum enclosing circle, which is exact while more than half of the disc shows (checked by the
  circle keeping the marker's full radius); the confidence is the visible fraction;
- mostly hidden (below `MIN_VISIBLE`): confidence 0, and `pose_angles` interpolates it over time;
  a hidden wrist whose elbow and palm (or open fingertip) are seen is put back on that line instead
  (both markers lie on the forearm's axis, `skeleton.PALM` and `PALM + FINGER` beyond the wrist).
"""

from __future__ import annotations

import cv2
import numpy as np

from pepper_sim.demonstrator.skeleton import FINGER, FOREARM, MARKERS, PALM

COLOUR_TOLERANCE = 40  # per channel, 0..255 (rendered marker colours are exact; this absorbs codec noise)
FULL_VISIBLE = 0.9  # visible fraction above which the centroid is used
MIN_VISIBLE = 0.35  # visible fraction below which the marker counts as not detected
CIRCLE_RADIUS = 0.9  # a partly hidden marker counts only if its enclosing circle keeps this share of the full radius
HAND_TIPS = (4, 8, 12, 16, 20)  # OpenPose hand model indices filled from the fingertip marker
HAND_KNUCKLES = (5, 9, 13, 17)  # and from the palm marker; 0 is the wrist
COCO18 = 18


def _tables() -> tuple[np.ndarray, np.ndarray]:
    """Channel LUT (value -> level 0/1/2 for 0/128/255 within the tolerance, 3 otherwise) and the
    table from a pixel's level code (r * 16 + g * 4 + b) to its marker index (len(MARKERS) = none)."""
    levels = np.full(256, 3, dtype=np.uint8)
    for level, centre in enumerate((0, 128, 255)):
        levels[max(centre - COLOUR_TOLERANCE, 0):min(centre + COLOUR_TOLERANCE, 255) + 1] = level
    table = np.full(64, len(MARKERS), dtype=np.uint8)
    for j, (_, _, rgb) in enumerate(MARKERS.values()):
        r, g, b = (int(levels[c]) for c in rgb)
        table[r * 16 + g * 4 + b] = j
    return levels, table


_LEVELS, _TABLE = _tables()


def label_image(frames: np.ndarray) -> np.ndarray:
    """(T, H, W, 3) RGB -> (T, H, W) uint8 marker index of each pixel (len(MARKERS) where no marker)."""
    out = np.empty(frames.shape[:3], dtype=np.uint8)
    for i, frame in enumerate(frames):
        lv = cv2.LUT(frame, _LEVELS)
        out[i] = _TABLE[lv[..., 0] * 16 + lv[..., 1] * 4 + lv[..., 2]]
    return out


def segment(frames: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(T, H, W, 3) RGB -> label image (T, H, W), areas (T, M) and centroids (T, M, 2) of every marker of
    `MARKERS`, in pixels (x right, y down; NaN where the marker has no pixel)."""
    labels = label_image(frames)
    t, m = labels.shape[0], len(MARKERS)
    frame, ys, xs = np.nonzero(labels < m)
    index = frame * m + labels[frame, ys, xs]
    areas = np.bincount(index, minlength=t * m).reshape(t, m).astype(np.float64)
    sx = np.bincount(index, weights=xs, minlength=t * m).reshape(t, m)
    sy = np.bincount(index, weights=ys, minlength=t * m).reshape(t, m)
    with np.errstate(invalid="ignore", divide="ignore"):
        centroids = np.stack([sx / areas, sy / areas], axis=2)
    return labels, areas, centroids


def enclosing_circle(labels: np.ndarray, marker: int) -> tuple[float, float, float]:
    """``cv2.minEnclosingCircle`` (x, y, radius) of one marker's pixels in one (H, W) label image."""
    (cx, cy), radius = cv2.minEnclosingCircle(cv2.findNonZero((labels == marker).astype(np.uint8)))
    return cx, cy, radius


def locate(labels: np.ndarray, areas: np.ndarray, centroids: np.ndarray) -> np.ndarray:
    """Segmentation results -> (T, M, 3) marker centres (x, y) and confidence (visible fraction, or 0)."""
    seen = np.where(areas > 0, areas, np.nan)
    full = np.nanpercentile(seen, 90, axis=0) if np.isfinite(seen).any() else np.ones(areas.shape[1])
    full = np.where(np.isfinite(full), full, 1.0)
    visible = np.clip(areas / full[None, :], 0.0, 1.0)
    out = np.zeros((*areas.shape, 3))
    whole = visible >= FULL_VISIBLE
    out[whole, :2] = centroids[whole]
    out[whole, 2] = visible[whole]
    for i, j in np.argwhere(~whole & (visible >= MIN_VISIBLE)):
        cx, cy, radius = enclosing_circle(labels[i], j)
        if radius >= CIRCLE_RADIUS * np.sqrt(full[j] / np.pi):
            out[i, j] = (cx, cy, visible[i, j])
    return out


def recover_wrists(markers: np.ndarray) -> np.ndarray:
    """Fill hidden wrists from the elbow and the palm, else an open hand's fingertip, where both are seen (a copy).

    A fingertip counts only beyond the palm (farther from the elbow than forearm + palm, the forearm's
    pixel length being its median over the frames where elbow and wrist are both seen): a fist's
    fingertip curls back toward the wrist.
    """
    out = markers.copy()
    names = list(MARKERS)
    for side in ("r", "l"):
        w, e = names.index(f"{side}_wrist"), names.index(f"{side}_elbow")
        both = (out[:, w, 2] > 0) & (out[:, e, 2] > 0)
        lengths = np.linalg.norm(out[both, w, :2] - out[both, e, :2], axis=1)
        forearm_px = float(np.median(lengths)) if both.any() else 0.0
        for part, reach in (("palm", PALM), ("tip", PALM + FINGER)):  # distance beyond the wrist on the forearm axis
            p = names.index(f"{side}_{part}")
            span = np.linalg.norm(out[:, p, :2] - out[:, e, :2], axis=1)
            fill = (out[:, w, 2] == 0) & (out[:, e, 2] > 0) & (out[:, p, 2] > 0)
            if part == "tip":
                fill &= (forearm_px > 0) & (span > forearm_px * (FOREARM + PALM) / FOREARM)
            out[fill, w, :2] = out[fill, e, :2] + FOREARM / (FOREARM + reach) * (out[fill, p, :2] - out[fill, e, :2])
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
