"""The paper's statistical features of a sequence (section V-B): per joint, mean and SD over valid frames."""

from __future__ import annotations

import numpy as np

from evaluation.errors import EvaluationError

FEATURES = ("mean", "sd")  # feature axis of sequence_features; SD is the population SD (ddof=0, numpy's default)


def check_padded(angles_deg: np.ndarray, lengths: np.ndarray,
                 name: str = "angles_deg") -> tuple[np.ndarray, np.ndarray]:
    """Validate padded (N, T, 4) angles and (N,) lengths in 1..T; returns float64 angles and int64 lengths."""
    a = np.asarray(angles_deg)
    if a.dtype.kind not in "fiu" or a.ndim != 3 or a.shape[2] != 4:
        raise EvaluationError(f"field '{name}': must be numeric (N, T, 4), got {a.dtype} {a.shape}")
    n, t, _ = a.shape
    if n == 0 or t == 0:
        raise EvaluationError(f"field '{name}': empty, shape {a.shape}")
    lens = np.asarray(lengths)
    if lens.shape != (n,) or lens.dtype.kind not in "iu":
        raise EvaluationError(f"field 'lengths': must be integers of shape ({n},), got {lens.dtype} {lens.shape}")
    bad = np.flatnonzero((lens < 1) | (lens > t))
    if bad.size:
        raise EvaluationError(f"field 'lengths': value {int(lens[bad[0]])} at index {int(bad[0])} outside 1..{t}")
    a = a.astype(np.float64)
    valid = np.arange(t)[None, :] < lens[:, None]
    finite = np.isfinite(a).all(axis=2) | ~valid
    if not finite.all():
        i, j = np.argwhere(~finite)[0]
        raise EvaluationError(f"field '{name}': non-finite value at sequence {i}, frame {j}")
    return a, lens.astype(np.int64)


def sequence_features(angles_deg: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """(N, T, 4) padded angles and (N,) lengths -> (N, 4, 2): [..., 0] mean, [..., 1] SD over valid frames."""
    a, lens = check_padded(angles_deg, lengths)
    valid = (np.arange(a.shape[1])[None, :] < lens[:, None])[..., None]
    a = np.where(valid, a, 0.0)
    mean = a.sum(axis=1) / lens[:, None]
    dev = np.where(valid, a - mean[:, None, :], 0.0)
    sd = np.sqrt((dev**2).sum(axis=1) / lens[:, None])
    return np.stack([mean, sd], axis=-1)
