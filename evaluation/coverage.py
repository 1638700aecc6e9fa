"""Coverage and novelty (beyond the paper): do the samples spread over the demonstrations without copying them?

Each sample is matched to its nearest training demonstration under diversity's resampled-L2 distance
(`evaluation.diversity.resample`: valid frames stretched to 32, RMS over frames and joints, degrees).

- **coverage**: how many distinct training demos are some sample's nearest, and the largest share of the
  samples that one training demo takes. One template scores 1 demo / 100 %.
- **novelty**: the median distance from a sample to its nearest training demo. Copies score 0.

Neither is evidence alone: a copy of the training data covers every demo (novelty 0), random noise is
novel and spread (and fails the intervals), a template is neither. Read them with diversity and robustness.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from evaluation.diversity import RESAMPLE_FRAMES, resample, rms_distances

# A training demo nearest to more than this share of the samples counts as a collapse (the failure hint).
COLLAPSE_SHARE = 0.4
# Two demonstrations closer than this (resampled-L2, degrees) are near-duplicates; the closest distinct pair of the
# real training demos is 4.3 deg apart (fly), the median nearest neighbour 6-10 deg.
NEAR_DUPLICATE_DEG = 1.0


def nearest_demos(samples_deg: np.ndarray, lengths: np.ndarray, train_deg: np.ndarray,
                  train_lengths: np.ndarray, frames: int = RESAMPLE_FRAMES) -> tuple[np.ndarray, np.ndarray]:
    """(N,) index of each sample's nearest training demo (first of ties) and (N,) that distance in degrees."""
    s = resample(samples_deg, lengths, frames).reshape(len(lengths), -1)
    t = resample(train_deg, train_lengths, frames).reshape(len(train_lengths), -1)
    d = rms_distances(s, t)  # (N, M): exact, so copies score 0
    index = d.argmin(axis=1)
    return index, d[np.arange(len(index)), index]


def pairwise_distances(angles_deg: np.ndarray, lengths: np.ndarray, frames: int = RESAMPLE_FRAMES) -> np.ndarray:
    """(N, N) resampled-L2 distances (degrees) between all sequences."""
    r = resample(angles_deg, lengths, frames).reshape(len(lengths), -1)
    return rms_distances(r, r)


def duplicates(angles_deg: np.ndarray, lengths: np.ndarray,
               threshold_deg: float = NEAR_DUPLICATE_DEG) -> list[dict[str, Any]]:
    """Pairs (i < j) of sequences closer than ``threshold_deg``: {"a", "b", "distance", "identical"} (identical =
    the same length and exactly the same valid frames), closest first."""
    a, lens = np.asarray(angles_deg), np.asarray(lengths)
    d = pairwise_distances(a, lens)
    pairs = []
    for i, j in zip(*np.nonzero(np.triu(d < threshold_deg, k=1)), strict=True):
        same = lens[i] == lens[j] and np.array_equal(a[i, : lens[i]], a[j, : lens[j]])
        pairs.append({"a": int(i), "b": int(j), "distance": float(d[i, j]), "identical": bool(same)})
    return sorted(pairs, key=lambda p: (p["distance"], p["a"], p["b"]))


def spread(samples_deg: np.ndarray, lengths: np.ndarray, train_deg: np.ndarray,
           train_lengths: np.ndarray) -> dict[str, Any]:
    """{"coverage": distinct nearest demos, "top_share": largest share of one demo, "top_demo": its index,
    "novelty": median distance to the nearest demo (degrees)}."""
    index, dist = nearest_demos(samples_deg, lengths, train_deg, train_lengths)
    counts = np.bincount(index, minlength=len(train_lengths))
    return {"coverage": int((counts > 0).sum()), "top_share": float(counts.max() / len(index)),
            "top_demo": int(counts.argmax()), "novelty": float(np.median(dist))}


def describe_collapse(top_share: float, threshold: float = COLLAPSE_SHARE) -> str | None:
    """"samples collapse onto one demo (93 %)" when one demo is nearest to more than ``threshold`` of them."""
    if top_share <= threshold:
        return None
    return f"samples collapse onto one demo ({round(100 * top_share)} %)"
