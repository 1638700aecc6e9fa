"""Held-out balance: samples at one edge of the person's spread are refused, a copy of the person is accepted."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm

from evaluation.errors import EvaluationError
from evaluation.generalization import CENTRE_SHARE, heldout_balance, side_shares
from evaluation.intervals import NOISE_FLOOR_DEG

CENTRES = np.array([[40.0, 8.0], [-80.0, 20.0], [-15.0, 2.0], [10.0, 5.0]])  # (4, 2) mean and SD features
SPREAD = np.array([[5.0, 2.0], [6.0, 3.0], [1.5, 0.8], [4.0, 1.0]])


def heldout(m: int = 10) -> np.ndarray:
    """(m, 4, 2) held-out features: evenly spread normal quantiles of every feature (deterministic)."""
    q = norm.ppf((np.arange(m) + 0.5) / m)
    return CENTRES + q[:, None, None] * SPREAD


def test_a_copy_of_the_heldout_distribution_is_balanced() -> None:
    h = heldout()
    assert np.allclose(side_shares(np.repeat(h, 10, axis=0), h), 0.5)
    fresh = CENTRES + np.random.default_rng(0).normal(size=(1000, 4, 2)) * SPREAD  # new draws of the same person
    assert side_shares(fresh, h).min() >= CENTRE_SHARE


def test_samples_at_one_edge_of_the_heldout_spread_are_refused() -> None:
    h = heldout()
    rng = np.random.default_rng(1)
    samples = np.repeat(h, 10, axis=0) + rng.normal(0, 0.01, (100, 4, 2))
    samples[:, 2, 0] = h[:, 2, 0].min() + rng.uniform(-0.2, 0.2, 100) * SPREAD[2, 0]  # RShoulderRoll mean at its edge
    shares = side_shares(samples, h)
    assert shares[2, 0] < CENTRE_SHARE <= np.delete(shares.ravel(), 4).min()
    # samples narrower than the person but centred pass; the same narrow samples shifted to one edge do not
    narrow = CENTRES + rng.normal(0, 0.1, (100, 4, 2)) * SPREAD
    assert side_shares(narrow, h).min() >= CENTRE_SHARE
    assert side_shares(narrow + 1.3 * SPREAD, h).min() < CENTRE_SHARE


def test_within_half_the_noise_floor_counts_half_on_each_side() -> None:
    h = np.repeat(CENTRES[None], 10, axis=0) + np.linspace(-0.02, 0.02, 10)[:, None, None]  # held perfectly still
    samples = np.repeat(CENTRES[None] + 0.03, 100, axis=0)  # 0.01 deg above all of them: below what extraction sees
    assert side_shares(samples, h).max() == 0.0
    assert np.allclose(side_shares(samples, h, NOISE_FLOOR_DEG), 0.5)


def test_the_balance_of_sequences_names_the_feature() -> None:
    t = np.arange(30)
    h = heldout()
    def sequences(features: np.ndarray) -> np.ndarray:  # a square wave per joint: exactly these mean and SD
        sign = np.where(t % 2 == 0, 1.0, -1.0)[None, :, None]
        return features[:, None, :, 0] + sign * features[:, None, :, 1]
    samples = np.repeat(h, 3, axis=0)
    lengths = np.full(len(samples), 30)
    samples[:, 3, 1] = h[:, 3, 1].max() + 1.0  # RElbowRoll SD above every held-out demonstration: not balanced on
    assert heldout_balance(sequences(samples), lengths, sequences(h), np.full(10, 30))["share"] == 0.5
    samples[:, 1, 0] = h[:, 1, 0].max() + 1.0  # LElbowRoll mean above every held-out demonstration
    out = heldout_balance(sequences(samples), lengths, sequences(h), np.full(10, 30))
    assert out == {"share": 0.0, "feature": "LElbowRoll mean"}
    with pytest.raises(EvaluationError, match="heldout_features"):
        side_shares(samples, h[:0])


def test_a_skewed_person_accepts_samples_at_the_mean_and_still_refuses_an_edge() -> None:
    # a person who holds RShoulderRoll within a degree, but 2 of 30 takes 20 degrees above: the mean lies above the
    # band of ranks around the median, where a learner fit by squared error centres
    h = heldout(30)
    h[:, 2, 0] = CENTRES[2, 0] + norm.ppf((np.arange(30) + 0.5) / 30) * 0.5
    h[:2, 2, 0] += 20.0
    mean = h[:, 2, 0].mean()
    assert np.mean(h[:, 2, 0] > mean) < CENTRE_SHARE  # the person's own mean is off-centre by the median's band
    at_mean = np.repeat(h, 4, axis=0)
    at_mean[:, 2, 0] = mean + np.random.default_rng(2).normal(0, 0.05, len(at_mean))
    assert side_shares(at_mean, h, centres=("median",))[2, 0] < CENTRE_SHARE
    assert side_shares(at_mean, h).min() >= CENTRE_SHARE  # both centres: the default
    at_median = at_mean.copy()
    at_median[:, 2, 0] += np.median(h[:, 2, 0]) - mean
    assert side_shares(at_median, h).min() >= CENTRE_SHARE
    for edge in (h[2:, 2, 0].min(), mean + (mean - np.median(h[:, 2, 0]))):  # below every usual take; past the mean
        at_edge = at_mean.copy()
        at_edge[:, 2, 0] = edge
        assert side_shares(at_edge, h)[2, 0] < CENTRE_SHARE
    with pytest.raises(EvaluationError, match="centres"):
        side_shares(at_mean, h, centres=("mode",))


def test_on_a_symmetric_person_the_mean_centre_changes_nothing() -> None:
    h = heldout(30)
    rng = np.random.default_rng(3)
    for shift in (0.0, 0.5, 1.3):
        samples = CENTRES + shift * SPREAD + rng.normal(0, 0.1, (100, 4, 2)) * SPREAD
        assert np.allclose(side_shares(samples, h, centres=("median",)), side_shares(samples, h))
