"""Synthetic OpenPose keypoints of a person facing the camera."""

from __future__ import annotations

import numpy as np


def skeleton(sh_r: float, el_r: float, sh_l: float, el_l: float, k: int = 18) -> np.ndarray:
    """One frame (k, 3) of a person facing the camera with the given person-side shoulder/elbow angles.

    Shoulder angle: degrees the upper arm is raised outward from hanging down; elbow angle: bend,
    0 = straight, the forearm turning upward (towards the head).
    """
    kp = np.zeros((k, 3))
    kp[:8, 2] = 1.0
    kp[1, :2] = (320, 100)
    kp[2, :2], kp[5, :2] = (270, 100), (370, 100)
    for sh, el, wr, a, b, side in ((2, 3, 4, sh_r, el_r, -1), (5, 6, 7, sh_l, el_l, 1)):
        up = np.radians(a)
        kp[el, :2] = kp[sh, :2] + 60 * np.array([side * np.sin(up), np.cos(up)])
        fore = up + np.radians(b)
        kp[wr, :2] = kp[el, :2] + 50 * np.array([side * np.sin(fore), np.cos(fore)])
    return kp
