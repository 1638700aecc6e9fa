"""Coverage and novelty, checked against what trivial generators score: a copy of the training data, the mean
template and random noise (each fools some metric; together with the intervals none passes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from evaluation.coverage import describe_collapse, nearest_demos, spread
from evaluation.diversity import diversity, resample
from evaluation.failures import describe_failures, failure_breakdown
from evaluation.intervals import Intervals
from pepper_sim.files.importers import load_icdl2022


@pytest.fixture(scope="module")
def real(icdl_dir: Path):
    m = load_icdl2022(icdl_dir)
    train = m.where(split="train")
    return m, train, Intervals.fit(train.angles_deg, train.lengths, train.labels)


def test_nearest_demo_matches_a_direct_loop() -> None:
    rng = np.random.default_rng(0)
    samples, train = rng.normal(0, 20, (30, 25, 4)), rng.normal(0, 20, (7, 31, 4))
    ls, lt = rng.integers(5, 26, 30), rng.integers(5, 32, 7)
    index, dist = nearest_demos(samples, ls, train, lt)
    rs, rt = resample(samples, ls), resample(train, lt)
    d = np.array([[np.sqrt(((a - b) ** 2).mean()) for b in rt] for a in rs])
    np.testing.assert_array_equal(index, d.argmin(1))
    np.testing.assert_allclose(dist, d.min(1), rtol=1e-12)


def test_a_copy_of_the_training_data_covers_everything_but_scores_zero_novelty(real) -> None:
    _, train, _ = real
    for label in train.classes:
        tr = train.where(label=label)
        s = spread(tr.angles_deg, tr.lengths, tr.angles_deg, tr.lengths)
        assert s["novelty"] == 0.0  # only novelty sees the copy
        assert s["coverage"] >= len(tr) - 1 and s["top_share"] <= 2 / len(tr)  # dance_6 and dance_10 are identical


def test_the_mean_template_collapses_onto_one_demo(real) -> None:
    _, train, _ = real
    for label in train.classes:
        tr = train.where(label=label)
        template = np.repeat(resample(tr.angles_deg, tr.lengths).mean(0)[None], 100, axis=0)
        s = spread(template, np.full(100, template.shape[1]), tr.angles_deg, tr.lengths)
        assert s["coverage"] == 1 and s["top_share"] == 1.0  # coverage sees the template (novelty does not: 5-8 deg)
        assert describe_collapse(s["top_share"]) == "samples collapse onto one demo (100 %)"


def test_random_noise_is_novel_and_spread_but_fails_the_intervals(real) -> None:
    m, train, intervals = real
    for label in train.classes:
        tr, te = train.where(label=label), m.where(label=label, split="test")
        mean = resample(tr.angles_deg, tr.lengths).mean(0)
        noise = mean[None] + np.random.default_rng(1).normal(0, 30, (100, *mean.shape))
        lengths = np.full(100, mean.shape[0])
        s, t = spread(noise, lengths, tr.angles_deg, tr.lengths), spread(te.angles_deg, te.lengths, tr.angles_deg,
                                                                          tr.lengths)
        assert s["coverage"] >= 10 and s["novelty"] > 2 * t["novelty"]  # far from every demo (30 vs 7.5-12)
        assert diversity(noise, lengths, tr.angles_deg, tr.lengths) > 2.0
        # the intervals see the noise (measured 0.0 / 0.1 / 0.0; the real test demos pass 0.6 / 0.9 / 0.6)
        assert intervals.sample_accuracy(label, noise, lengths, "medium") <= 0.1


def test_real_test_demos_spread_over_the_training_demos(real) -> None:
    m, train, _ = real
    for label in train.classes:
        tr, te = train.where(label=label), m.where(label=label, split="test")
        s = spread(te.angles_deg, te.lengths, tr.angles_deg, tr.lengths)
        assert s["coverage"] >= 6 and s["top_share"] <= 0.3 and s["novelty"] >= 7.0  # measured 6-7, <= 0.3, 7.5-12


def test_the_hint_names_a_collapse(real) -> None:
    _, train, intervals = real
    tr = train.where(label="fly")
    copies = np.repeat(tr.angles_deg[:1], 100, axis=0)
    lengths = np.full(100, int(tr.lengths[0]))
    breakdown = failure_breakdown(intervals, "fly", copies, lengths, "medium")
    assert describe_failures(breakdown, top_share=0.93) == "fly: samples collapse onto one demo (93 %)"
    assert describe_failures(breakdown, top_share=0.3) == describe_failures(breakdown)
    assert describe_collapse(0.4) is None and describe_collapse(0.41) == "samples collapse onto one demo (41 %)"
