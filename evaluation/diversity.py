"""Diversity (beyond the paper): do generated samples vary as much as the real demonstrations?

The interval metric rewards a model that always outputs the class mean. Diversity is

    mean pairwise distance among the samples / mean pairwise distance among the class's real demos,

where the distance between two sequences is **resampled-L2**: each sequence's valid frames are
linearly resampled to ``RESAMPLE_FRAMES`` frames and the distance is the RMS over frames and the 4
joints of the difference, in degrees. Resampling (rather than DTW) was chosen because the classes
repeat a fixed number of periods and differ mainly in speed: stretching to a common length aligns
the periods, and it is exact, cheap and fully vectorised (DTW is O(T^2) per pair and can warp two
different motions onto each other). A healthy generator scores near 1, mode collapse near 0; the
real demos against themselves score exactly 1 and identical copies exactly 0.
"""

from __future__ import annotations

import numpy as np

from evaluation.errors import EvaluationError
from evaluation.features import check_padded

RESAMPLE_FRAMES = 32  # about the dataset's 27-33 frames
_CHUNK = 64  # rows of the pairwise-distance broadcast computed at once (bounds memory)


def resample(angles_deg: np.ndarray, lengths: np.ndarray, frames: int = RESAMPLE_FRAMES) -> np.ndarray:
    """(N, T, 4) padded sequences -> (N, frames, 4), each valid part linearly stretched to ``frames``."""
    a, lens = check_padded(angles_deg, lengths)
    pos = np.linspace(0.0, 1.0, frames)[None, :] * (lens[:, None] - 1)  # (N, frames) fractional frame index
    lo = np.floor(pos).astype(np.int64)
    hi = np.minimum(lo + 1, lens[:, None] - 1)
    w = (pos - lo)[..., None]
    rows = np.arange(a.shape[0])[:, None]
    return a[rows, lo] * (1.0 - w) + a[rows, hi] * w


def rms_distances(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(N, M) root-mean-square distances between the rows of (N, D) ``x`` and (M, D) ``y`` (exact: a copy is 0)."""
    return np.sqrt(((x[:, None, :] - y[None, :, :]) ** 2).mean(axis=2))


def mean_pairwise_distance(angles_deg: np.ndarray, lengths: np.ndarray, frames: int = RESAMPLE_FRAMES) -> float:
    """Mean resampled-L2 distance (degrees RMS) over all unordered pairs; needs N >= 2."""
    r = resample(angles_deg, lengths, frames).reshape(len(lengths), -1)
    n = r.shape[0]
    if n < 2:
        raise EvaluationError(f"field 'angles_deg': diversity needs at least 2 sequences, got {n}")
    total = 0.0
    for start in range(0, n, _CHUNK):
        block = r[start:start + _CHUNK]
        d = rms_distances(block, r)  # (chunk, n)
        upper = np.arange(n)[None, :] > np.arange(start, start + len(block))[:, None]
        total += float(d[upper].sum())
    return total / (n * (n - 1) / 2)


def diversity(samples_deg: np.ndarray, lengths: np.ndarray,
              reference_deg: np.ndarray, ref_lengths: np.ndarray) -> float:
    """Mean pairwise distance of the samples / that of the reference (real) demonstrations."""
    ref = mean_pairwise_distance(reference_deg, ref_lengths)
    if ref == 0.0:
        raise EvaluationError("field 'reference_deg': the reference demonstrations are all identical")
    return mean_pairwise_distance(samples_deg, lengths) / ref
