"""Data for the learner: normalisation, padded batches with masks, and the demonstration stream.

Arrays in, arrays/tensors out: this module knows nothing of motion files or the simulator.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any, NamedTuple

import numpy as np
import torch

from vae.errors import VaeError

SCALE_DEG = 180.0  # the paper: degrees / 180, so planar angles in [-180, 180] map into [-1, 1]
N_ANGLES = 4


def normalize(deg: np.ndarray) -> np.ndarray:
    """Planar degrees -> learner units (deg / 180) as float32; refuses non-finite or |deg| > 180."""
    a = np.asarray(deg, dtype=np.float64)
    if not np.isfinite(a).all():
        raise VaeError(f"field 'angles_deg': non-finite value at index {tuple(np.argwhere(~np.isfinite(a))[0])}")
    if a.size and np.abs(a).max() > SCALE_DEG:
        idx = np.unravel_index(np.argmax(np.abs(a)), a.shape)
        raise VaeError(f"field 'angles_deg': value {a[idx]} at index {tuple(int(i) for i in idx)} outside ±180")
    return (a / SCALE_DEG).astype(np.float32)


def denormalize(x: np.ndarray | torch.Tensor) -> np.ndarray:
    """Learner units -> planar degrees (x * 180) as float32 numpy (generated values are not clipped)."""
    if isinstance(x, torch.Tensor):
        x = x.detach().cpu().numpy()
    return (np.asarray(x, dtype=np.float64) * SCALE_DEG).astype(np.float32)


def as_sequence(s: np.ndarray | torch.Tensor, i: int, max_len: int | None = None, width: int = N_ANGLES) -> np.ndarray:
    """Sequence ``i`` of a list as float32 (T, ``width``): numeric, finite, 1 <= T (<= ``max_len`` if given)."""
    if isinstance(s, torch.Tensor):
        s = s.detach().cpu().numpy()
    a = np.asarray(s)
    if a.dtype.kind not in "fiu":
        raise VaeError(f"field 'sequences[{i}]': non-numeric dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] != width or a.shape[0] == 0 or (max_len is not None and a.shape[0] > max_len):
        most = "" if max_len is None else f" <= {max_len}"
        raise VaeError(f"field 'sequences[{i}]': shape must be (T, {width}) with 1 <= T{most}, got {a.shape}")
    if not np.isfinite(a).all():
        raise VaeError(f"field 'sequences[{i}]': non-finite value at frame {int(np.argwhere(~np.isfinite(a))[0, 0])}")
    return a.astype(np.float32)


def check_sequences(sequences: Sequence[np.ndarray | torch.Tensor], max_len: int,
                    width: int = N_ANGLES) -> list[np.ndarray]:
    """A non-empty list of normalised sequences, each checked by `as_sequence` (at most ``max_len`` frames)."""
    if not isinstance(sequences, list | tuple) or len(sequences) == 0:
        raise VaeError(f"field 'sequences': expected a non-empty list of (T, {width}) arrays, got "
                       f"{type(sequences).__name__}")
    return [as_sequence(s, i, max_len, width) for i, s in enumerate(sequences)]



def make_batch(sequences: Sequence[np.ndarray | torch.Tensor], labels: Sequence[int],
               width: int = N_ANGLES) -> dict[str, torch.Tensor]:
    """Pad normalised (T_i, F) sequences to the longest: {x (B,T,F) float32, y (B,) long, mask (B,T) bool, lengths}.

    ``mask`` is True on valid frames; padding is zero. F = ``width``: the 4 angles, or the angles and the flag
    channels (`vae.config.ModelConfig.flag_channels`).
    """
    if len(sequences) == 0:
        raise VaeError("field 'sequences': empty batch")
    if len(labels) != len(sequences):
        raise VaeError(f"field 'labels': {len(labels)} labels for {len(sequences)} sequences")
    arrays = [as_sequence(s, i, width=width) for i, s in enumerate(sequences)]
    y = np.asarray(labels)
    if y.dtype.kind not in "iu" or (y < 0).any():
        raise VaeError(f"field 'labels': must be non-negative integers, got {y.tolist()}")
    lengths = np.array([len(a) for a in arrays], dtype=np.int64)
    x = np.zeros((len(arrays), int(lengths.max()), width), dtype=np.float32)
    for i, a in enumerate(arrays):
        x[i, : len(a)] = a
    mask = np.arange(x.shape[1])[None, :] < lengths[:, None]
    return {
        "x": torch.from_numpy(x),
        "y": torch.from_numpy(y.astype(np.int64)),
        "mask": torch.from_numpy(mask),
        "lengths": torch.from_numpy(lengths),
    }


class Demo(NamedTuple):
    """One demonstration of the stream."""

    index: int  # position in the arrays the stream was built from
    label: str  # class label
    sequence: np.ndarray  # (T, 4) normalised valid frames


class DemoStream:
    """Yields demonstrations one at a time.

    Default order is task-incremental: all demos of the first class, then the second, ...;
    classes in ``class_order`` (default: order of first appearance), demos shuffled within a class
    by ``seed``. ``order`` (indices) replaces all of that with an explicit order.
    ``per_class`` keeps only the first n demos of each class (after shuffling).
    """

    def __init__(self, sequences: Sequence[np.ndarray], labels: Sequence[str], *, seed: int = 0,
                 class_order: Sequence[str] | None = None, order: Sequence[int] | None = None,
                 per_class: int | None = None) -> None:
        if len(sequences) != len(labels):
            raise VaeError(f"field 'labels': {len(labels)} labels for {len(sequences)} sequences")
        if len(sequences) == 0:
            raise VaeError("field 'sequences': empty stream")
        self._sequences = [as_sequence(s, i) for i, s in enumerate(sequences)]
        self._labels = [str(label) for label in labels]
        present = list(dict.fromkeys(self._labels))
        if order is not None:
            if class_order is not None or per_class is not None:
                raise VaeError("field 'order': an explicit order excludes class_order and per_class")
            bad = [i for i in order if not 0 <= int(i) < len(self._sequences)]
            if bad:
                raise VaeError(f"field 'order': index {bad[0]} outside 0..{len(self._sequences) - 1}")
            self._order = [int(i) for i in order]
            return
        classes = list(class_order) if class_order is not None else present
        unknown = [c for c in classes if c not in present]
        if unknown:
            raise VaeError(f"field 'class_order': class {unknown[0]!r} has no demonstrations (have {present})")
        if per_class is not None and per_class < 1:
            raise VaeError(f"field 'per_class': must be >= 1, got {per_class}")
        rng = np.random.default_rng(seed)
        labels_arr = np.asarray(self._labels)
        self._order = []
        for c in classes:
            idx = rng.permutation(np.flatnonzero(labels_arr == c))
            self._order.extend(int(i) for i in idx[:per_class])

    @classmethod
    def from_padded(cls, x: np.ndarray, lengths: np.ndarray, labels: Sequence[str], **kwargs: Any) -> DemoStream:
        """Build from padded (N, T, 4) normalised arrays and their lengths (e.g. a motion file's, normalised)."""
        x = np.asarray(x)
        lengths = np.asarray(lengths)
        if x.ndim != 3 or lengths.shape != (x.shape[0],):
            raise VaeError(f"field 'lengths': shape {lengths.shape} does not match x {x.shape}")
        return cls([x[i, : int(n)] for i, n in enumerate(lengths)], labels, **kwargs)

    @property
    def order(self) -> list[int]:
        """The indices in the order they are yielded."""
        return list(self._order)

    @property
    def classes(self) -> list[str]:
        """Classes in the order they are first yielded."""
        return list(dict.fromkeys(self._labels[i] for i in self._order))

    def __len__(self) -> int:
        return len(self._order)

    def __iter__(self) -> Iterator[Demo]:
        for i in self._order:
            yield Demo(i, self._labels[i], self._sequences[i])
