"""Failure breakdown: which joint and feature push samples out of their class's intervals, low or high.

This is what the teaching loop tells the person, e.g. "fly: left elbow SD too low in 40 %".
"""

from __future__ import annotations

from typing import Any

import numpy as np

from evaluation.coverage import describe_collapse
from evaluation.features import FEATURES, sequence_features
from evaluation.intervals import Intervals, level_fraction
from pepper_sim.files.motion_file import PLANAR_COLUMNS

JOINT_NAMES = {"LShoulderRoll": "left shoulder", "LElbowRoll": "left elbow",
               "RShoulderRoll": "right shoulder", "RElbowRoll": "right elbow"}  # robot sides
FEATURE_NAMES = {"mean": "mean", "sd": "SD"}


def failure_breakdown(intervals: Intervals, label: str, angles_deg: np.ndarray, lengths: np.ndarray,
                      level: str | float) -> dict[str, Any]:
    """Per joint x feature, the fraction of the N samples below / above the widened interval.

    Returns {"label", "level", "n", "sample_accuracy",
    "failures": {joint: {"mean"|"sd": {"low": fraction, "high": fraction}}}}.
    """
    level_fraction(level)
    feats = sequence_features(angles_deg, lengths)
    low, high = intervals.bounds(label, level)
    below, above = feats < low, feats > high
    return {
        "label": label,
        "level": level,
        "n": int(feats.shape[0]),
        "sample_accuracy": float((~(below | above)).all(axis=(1, 2)).mean()),
        "failures": {
            joint: {feat: {"low": float(below[:, j, f].mean()), "high": float(above[:, j, f].mean())}
                    for f, feat in enumerate(FEATURES)}
            for j, joint in enumerate(PLANAR_COLUMNS)
        },
    }


def describe_failures(breakdown: dict[str, Any], top: int = 3, top_share: float | None = None) -> str:
    """One line for a person: the ``top`` most frequent failures, e.g. "fly: left elbow SD too low in 40 %", and
    with ``top_share`` (`evaluation.coverage.spread`) a collapse: "fly: samples collapse onto one demo (93 %)"."""
    line = _failure_line(breakdown, top)
    collapse = None if top_share is None else describe_collapse(top_share)
    if collapse is None:
        return line
    label = breakdown["label"]
    if line.startswith(f"{label}: all "):
        return f"{label}: {collapse}"
    return f"{line}; {collapse}"


def _failure_line(breakdown: dict[str, Any], top: int) -> str:
    label, level = breakdown["label"], breakdown["level"]
    items = [(frac, joint, feat, side)
             for joint, per_feat in breakdown["failures"].items()
             for feat, sides in per_feat.items()
             for side, frac in sides.items() if frac > 0]
    if not items:
        return f"{label}: all {breakdown['n']} samples inside the {level} intervals"
    items.sort(key=lambda it: (-it[0], PLANAR_COLUMNS.index(it[1]), it[2], it[3]))
    parts = [f"{JOINT_NAMES[joint]} {FEATURE_NAMES[feat]} too {side} in {round(100 * frac)} %"
             for frac, joint, feat, side in items[:top]]
    return f"{label}: " + "; ".join(parts)
