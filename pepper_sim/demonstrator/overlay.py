"""Draw the detected keypoints and the skeleton over camera frames (for demo videos)."""

from __future__ import annotations

import cv2
import numpy as np

BONES = ((1, 2), (2, 3), (3, 4), (1, 5), (5, 6), (6, 7), (1, 0), (1, 8), (1, 11))  # COCO-18 pairs drawn
COLOUR = (255, 255, 255)


def draw_detections(frames: np.ndarray, keypoints: np.ndarray, caption: str = "") -> list[np.ndarray]:
    """Copies of (T, H, W, 3) frames with the (T, 18, 3) detected keypoints joined by lines and a caption."""
    out = []
    for frame, kp in zip(frames, keypoints, strict=True):
        img = np.ascontiguousarray(frame).copy()
        xy = np.rint(kp[:, :2]).astype(int)
        for a, b in BONES:
            if kp[a, 2] > 0 and kp[b, 2] > 0:
                cv2.line(img, (int(xy[a, 0]), int(xy[a, 1])), (int(xy[b, 0]), int(xy[b, 1])), COLOUR, 1, cv2.LINE_AA)
        if caption:
            cv2.putText(img, caption, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, COLOUR, 1, cv2.LINE_AA)
        out.append(img)
    return out
