"""Failure breakdown: which joint and feature fail, low or high, and the hint a person reads."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from evaluation.errors import EvaluationError
from evaluation.failures import describe_failures, failure_breakdown
from evaluation.intervals import Intervals
from pepper_sim.files.importers import load_icdl2022


def _square(means: list[float], sds: list[float], t: int = 20) -> np.ndarray:
    sign = np.where(np.arange(t) % 2 == 0, 1.0, -1.0)[:, None]
    return np.asarray(means, dtype=float)[None, :] + sign * np.asarray(sds, dtype=float)[None, :]


@pytest.fixture()
def intervals() -> Intervals:
    demos = np.stack([_square([10] * 4, [5] * 4), _square([20] * 4, [15] * 4)])
    return Intervals.fit(demos, np.array([20, 20]), ["fly", "fly"])


def test_breakdown_counts_low_and_high_per_joint_and_feature(intervals: Intervals) -> None:
    samples = np.stack(
        [_square([15, 15, 15, 15], [10, 1, 10, 10])] * 4  # left elbow SD too low
        + [_square([15, 15, 15, 40], [10, 10, 10, 10])] * 1  # right elbow mean too high
        + [_square([15] * 4, [10] * 4)] * 5  # fine
    )
    b = failure_breakdown(intervals, "fly", samples, np.full(10, 20), "medium")
    assert b["n"] == 10 and b["sample_accuracy"] == 0.5 and b["level"] == "medium"
    assert b["failures"]["LElbowRoll"]["sd"] == {"low": 0.4, "high": 0.0}
    assert b["failures"]["RElbowRoll"]["mean"] == {"low": 0.0, "high": 0.1}
    total = sum(v for j in b["failures"].values() for f in j.values() for v in f.values())
    assert total == pytest.approx(0.5)
    assert describe_failures(b) == "fly: left elbow SD too low in 40 %; right elbow mean too high in 10 %"
    assert describe_failures(b, top=1) == "fly: left elbow SD too low in 40 %"


def test_breakdown_agrees_with_sample_accuracy_on_real_data(icdl_dir: Path) -> None:
    m = load_icdl2022(icdl_dir)
    train = m.where(split="train")
    iv = Intervals.fit(train.angles_deg, train.lengths, train.labels)
    wave = m.where(label="wave")
    for level in ("difficult", "medium", "easy"):
        b = failure_breakdown(iv, "fly", wave.angles_deg, wave.lengths, level)
        assert b["sample_accuracy"] == iv.sample_accuracy("fly", wave.angles_deg, wave.lengths, level)
    assert "too" in describe_failures(b)
    test = m.where(label="fly", split="test")
    b = failure_breakdown(iv, "fly", test.angles_deg, test.lengths, "difficult")
    ok = describe_failures(failure_breakdown(iv, "fly", train.where(label="fly").angles_deg,
                                             train.where(label="fly").lengths, "difficult"))
    assert ok == "fly: all 20 samples inside the difficult intervals"
    assert b["sample_accuracy"] < 1.0 and describe_failures(b).startswith("fly: ")


def test_unknown_level_or_label(intervals: Intervals) -> None:
    x = _square([15] * 4, [10] * 4)[None]
    with pytest.raises(EvaluationError, match="level"):
        failure_breakdown(intervals, "fly", x, np.array([20]), "extreme")
    with pytest.raises(EvaluationError, match="wave"):
        failure_breakdown(intervals, "wave", x, np.array([20]), "easy")
