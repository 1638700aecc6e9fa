"""Held-out balance (beyond the paper): do a class's samples represent the person, not just pass the intervals?

Passing the intervals is one-sided: samples that all sit near one edge of the person's spread pass them (the
intervals are the min/max of the training demonstrations, widened), and so do samples that learned the few
demonstrations they were shown. The held-out balance is a two-sample (sign) criterion on the paper's 8 features:
per feature, the share of the person's held-out demonstrations on the less populated side of the samples' median
(`side_shares`; a demonstration within half the noise floor of the median counts half on each side, so that a
feature the person holds still is not judged on what the angle extraction cannot resolve). A copy of the held-out
demonstrations has half of them on each side (0.5); samples at one edge of the held-out spread have none (0.0). The
class's balance is the smallest over the 4 joints' mean angles (`BALANCED`, `heldout_balance`); the ``generalize``
stop rule asks for at least `CENTRE_SHARE`: 2 of 10 held-out demonstrations on each side of the samples' median.

It asks for the samples' centre, not their spread: the learner's samples vary less than the person (their features'
SD is a fraction of the demonstrations'), so a criterion of spread (the samples' intervals covering the held-out
demonstrations) is not met even after 20 demonstrations. Where each joint is, not how much it moves: the samples'
SD features sit at one edge of the held-out ones for 10 and more demonstrations in a row whatever is shown (the
learner's own bias; the intervals still judge them). Ranks, not means and SDs of the held-out features: one
outlying demonstration of ten widens an SD enough to hide samples above all the others (evaluation/README.md,
Generalization).

Two centres of the person (`CENTRES`). The sign criterion puts the person's centre at the median of the
demonstrations. A learner fit by squared error converges to their mean instead, and on a skewed feature (a person
whose occasional take holds an arm far from the usual, the others close together) the mean lies outside the central
band: at the 80th percentile or beyond, so that the person's own mean pose failed the criterion however many
demonstrations were shown. The "mean" centre moves the same band of ranks onto the person's mean: the demonstrations
are shifted by (mean - median) before they are counted, so a sample centre at the mean has the person's ranks on both
sides of it as the median has. A class's share per feature is the larger of the two: samples centred on the
person's median or mean pass, samples at one edge of the person's spread fail both. On a symmetric feature the two
are one.
"""

from __future__ import annotations

import numpy as np

from evaluation.errors import EvaluationError
from evaluation.features import FEATURES, sequence_features
from pepper_sim.files.motion_file import PLANAR_COLUMNS

CENTRE_SHARE = 0.2  # the generalize stop rule: at least this share of held-out demos on each side of every ...
BALANCED = ("mean",)  # ... feature of these kinds (FEATURES): where each joint is, not how much it moves
CENTRES = ("median", "mean")  # where the person's centre may be: the band of ranks around either (`side_shares`)


def side_shares(sample_features: np.ndarray, heldout_features: np.ndarray, floor: np.ndarray | None = None,
                centres: tuple[str, ...] = CENTRES) -> np.ndarray:
    """(N, 4, 2) sample features and (M, 4, 2) held-out features -> (4, 2): per feature the share of held-out
    demonstrations on the less populated side of the samples' median (ties, and with a (4, 2) ``floor`` those within
    floor / 2 of it, count half on each side); the largest over ``centres`` (`CENTRES`: "mean" counts the
    demonstrations shifted by their mean less their median)."""
    s, h = np.asarray(sample_features, dtype=np.float64), np.asarray(heldout_features, dtype=np.float64)
    if s.ndim != 3 or s.shape[1:] != (4, 2) or h.ndim != 3 or h.shape[1:] != (4, 2) or len(s) < 1 or len(h) < 1:
        raise EvaluationError(f"field 'heldout_features': need (N >= 1, 4, 2) samples and (M >= 1, 4, 2) held-out "
                              f"features, got {s.shape} and {h.shape}")
    if not centres or set(centres) - set(CENTRES):
        raise EvaluationError(f"field 'centres': {centres!r} must be one or more of {CENTRES}")
    tolerance = np.zeros((4, 2)) if floor is None else np.asarray(floor, dtype=np.float64) / 2
    shift = {"median": 0.0, "mean": h.mean(axis=0) - np.median(h, axis=0)}
    sample_median = np.median(s, axis=0)
    shares = []
    for centre in centres:
        offset = h + shift[centre] - sample_median
        tie = np.abs(offset) <= tolerance
        half = tie.sum(axis=0) / 2
        below, above = ((offset < 0) & ~tie).sum(axis=0) + half, ((offset > 0) & ~tie).sum(axis=0) + half
        shares.append(np.minimum(below, above) / len(h))
    return np.max(shares, axis=0)


def heldout_balance(samples_deg: np.ndarray, sample_lengths: np.ndarray, heldout_deg: np.ndarray,
                    heldout_lengths: np.ndarray, floor: np.ndarray | None = None,
                    centres: tuple[str, ...] = CENTRES) -> dict[str, float | str]:
    """{"share": the smallest of `side_shares` over the BALANCED features, "feature": where, e.g. "RShoulderRoll
    mean"} of the (N, T, 4) samples against the (M, T', 4) held-out demonstrations."""
    shares = side_shares(sequence_features(samples_deg, sample_lengths),
                         sequence_features(heldout_deg, heldout_lengths), floor, centres)
    judged = [FEATURES.index(name) for name in BALANCED]
    shares = np.where(np.isin(np.arange(len(FEATURES)), judged)[None, :], shares, np.inf)
    j, f = np.unravel_index(int(np.argmin(shares)), shares.shape)
    return {"share": float(shares[j, f]), "feature": f"{PLANAR_COLUMNS[j]} {FEATURES[f]}"}
