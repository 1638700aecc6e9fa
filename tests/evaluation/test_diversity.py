"""Diversity: real demos against themselves are 1, identical copies 0, collapse near 0."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from evaluation.diversity import diversity, mean_pairwise_distance, resample
from evaluation.errors import EvaluationError
from pepper_sim.files.importers import load_icdl2022


@pytest.fixture(scope="module")
def classes(icdl_dir: Path):
    m = load_icdl2022(icdl_dir)
    return {c: m.where(label=c, split="train") for c in m.classes}, m


def test_real_demos_against_themselves_score_one(classes) -> None:
    for m in classes[0].values():
        assert diversity(m.angles_deg, m.lengths, m.angles_deg, m.lengths) == pytest.approx(1.0, abs=1e-12)


def test_identical_copies_score_zero(classes) -> None:
    m = classes[0]["wave"]
    n = int(m.lengths[0])
    copies = np.repeat(m.angles_deg[:1, :n], 100, axis=0)
    assert diversity(copies, np.full(100, n), m.angles_deg, m.lengths) == 0.0


def test_mode_collapse_scores_low_and_test_split_near_one(classes) -> None:
    train, m = classes
    for label, tr in train.items():
        mean = resample(tr.angles_deg, tr.lengths).mean(axis=0)
        noisy = mean[None] + np.random.default_rng(0).normal(0, 1.0, (50, *mean.shape))
        assert diversity(noisy, np.full(50, mean.shape[0]), tr.angles_deg, tr.lengths) < 0.3
        te = m.where(label=label, split="test")
        assert 0.5 < diversity(te.angles_deg, te.lengths, tr.angles_deg, tr.lengths) < 2.0


def test_resampling_is_tempo_invariant() -> None:
    def motion(t: int) -> np.ndarray:
        phase = np.linspace(0, 4 * np.pi, t)
        return np.stack([30 * np.sin(phase), np.cos(phase), phase, 0 * phase], axis=1)[None]
    a, b = motion(27), motion(33)
    padded = np.zeros((2, 33, 4))
    padded[0, :27], padded[1] = a[0], b[0]
    assert mean_pairwise_distance(padded, np.array([27, 33])) < 1.0  # same motion, different speed
    ramp = np.linspace(0, 10, 11)[None, :, None].repeat(4, axis=2)
    np.testing.assert_allclose(resample(ramp, np.array([11]), frames=21)[0, :, 0], np.linspace(0, 10, 21))


def test_pairwise_distance_matches_a_direct_loop() -> None:
    rng = np.random.default_rng(2)
    x = rng.normal(0, 20, (70, 30, 4))  # more rows than one broadcast chunk
    lengths = rng.integers(5, 31, 70)
    x[np.arange(30)[None, :] >= lengths[:, None]] = 0
    r = resample(x, lengths)
    loop = np.mean([np.sqrt(((r[i] - r[j]) ** 2).mean()) for i in range(70) for j in range(i + 1, 70)])
    assert mean_pairwise_distance(x, lengths) == pytest.approx(loop, rel=1e-12)


def test_too_few_or_degenerate_inputs_are_errors() -> None:
    one = np.zeros((1, 5, 4))
    with pytest.raises(EvaluationError, match="at least 2"):
        mean_pairwise_distance(one, np.array([5]))
    same = np.zeros((3, 5, 4))
    with pytest.raises(EvaluationError, match="identical"):
        diversity(same, np.full(3, 5), same, np.full(3, 5))
