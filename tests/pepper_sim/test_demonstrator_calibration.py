"""Calibration of the synthetic demonstrator against the real ICDL 2022 data (figures: pepper_sim/README.md).

Everything goes through the pixels: demonstrations are rendered and their angles extracted. The
intervals are the metrics module's (`evaluation.intervals`), fit on the REAL training split.
"""

from __future__ import annotations

import numpy as np
import pytest

from evaluation.diversity import diversity
from evaluation.intervals import Intervals
from pepper_sim.demonstrator import Demonstrator
from pepper_sim.files.importers import load_icdl2022

REAL_CLASSES = ("wave", "dance", "fly")
N_DEMOS = 40  # two stratification blocks per class


@pytest.fixture(scope="module")
def real(icdl_dir):
    motions = load_icdl2022(icdl_dir)
    train = motions.where(split="train")
    return train, motions.where(split="test"), Intervals.fit(train.angles_deg, train.lengths, train.labels)


@pytest.fixture(scope="module")
def synthetic():
    demonstrator = Demonstrator(seed=0)
    out = {label: demonstrator.perform(label, N_DEMOS) for label in REAL_CLASSES}
    demonstrator.close()
    return out


@pytest.mark.parametrize("label", REAL_CLASSES)
def test_synthetic_demos_pass_their_own_real_intervals(real, synthetic, label):
    _, _, intervals = real
    s = synthetic[label]
    assert intervals.sample_accuracy(label, s.angles_deg, s.lengths, "medium") >= 0.9


@pytest.mark.parametrize("label", REAL_CLASSES)
def test_synthetic_demos_fail_other_classes_intervals(real, synthetic, label):
    _, _, intervals = real
    s = synthetic[label]
    for other in REAL_CLASSES:
        if other != label:
            assert intervals.sample_accuracy(other, s.angles_deg, s.lengths, "medium") <= 0.05


@pytest.mark.parametrize("label", REAL_CLASSES)
def test_intervals_of_20_synthetic_demos_accept_the_real_test_demos(real, synthetic, label):
    _, test, _ = real
    s = synthetic[label].select(np.arange(20))
    fitted = Intervals.fit(s.angles_deg, s.lengths, s.labels)
    t = test.where(label=label)
    assert fitted.sample_accuracy(label, t.angles_deg, t.lengths, "medium") >= 0.8


@pytest.mark.parametrize("label", REAL_CLASSES)
def test_diversity_against_the_real_demos(real, synthetic, label):
    train, _, _ = real
    s = synthetic[label].select(np.arange(20))
    r = train.where(label=label)
    assert 0.7 <= diversity(s.angles_deg, s.lengths, r.angles_deg, r.lengths) <= 1.3


def test_synthetic_flags_look_like_the_real_ones(real, synthetic):
    """Arm-up shares per class within 0.25 of the real training data's (wave: one arm up, dance: both)."""
    train, _, _ = real
    for label in REAL_CLASSES:
        r, s = train.where(label=label), synthetic[label]
        valid_r = np.arange(r.angles_deg.shape[1])[None, :] < r.lengths[:, None]
        valid_s = np.arange(s.angles_deg.shape[1])[None, :] < s.lengths[:, None]
        np.testing.assert_allclose(s.arm_up[valid_s].mean(axis=0), r.arm_up[valid_r].mean(axis=0), atol=0.25)
