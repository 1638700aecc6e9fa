"""Feature intervals per class x joint x feature and the paper's Sample Accuracy (section V-B).

``[a_low, a_high]`` is the min and max of the feature over the class's ground-truth training
demonstrations (the paper's intervals "based on the ground truth features"; min/max rather than
percentiles so that every training demonstration passes its own class by construction).
A tolerance level widens each interval by a fraction of its width on each side:
``[a_low - f (a_high - a_low), a_high + f (a_high - a_low)]`` with f = 0 (difficult), 0.15
(medium), 0.25 (easy). A sample is accepted when all 8 features lie inside (bounds inclusive).
Beyond the paper, `Intervals.with_floor` widens an interval narrower than the angle extraction's noise floor
(`NOISE_FLOOR_DEG`) to that width before the level's widening (teaching runs; never `reproduce`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from evaluation.errors import EvaluationError
from evaluation.features import FEATURES, sequence_features
from pepper_sim.files.motion_file import PLANAR_COLUMNS

LEVELS = {"difficult": 0.0, "medium": 0.15, "easy": 0.25}  # the paper's tolerance levels
DEFAULT_LEVEL = "medium"  # the level results are ranked, explained and filtered at unless told otherwise
SHARE_SLACK = 0.1  # share of frames every flag's share interval is widened by, at every level
# The narrowest interval the angle extraction can resolve, per joint (PLANAR_COLUMNS) x feature (mean, SD), degrees:
# twice the p95 feature error of the synthetic demonstrator's angles read back from its pixels against those it
# drew, the larger of the two arms, rounded up (benchmarks/noise_floor.py; evaluation/README.md, Noise floor).
NOISE_FLOOR_DEG = np.array([[0.16, 0.11], [0.29, 0.25], [0.16, 0.11], [0.29, 0.25]])


def level_fraction(level: str | float) -> float:
    """A level name of LEVELS, or a non-negative fraction, -> the widening fraction."""
    if isinstance(level, str):
        if level not in LEVELS:
            raise EvaluationError(f"field 'level': {level!r} is not one of {list(LEVELS)}")
        return LEVELS[level]
    f = float(level)
    if not np.isfinite(f) or f < 0:
        raise EvaluationError(f"field 'level': fraction {level!r} must be finite and >= 0")
    return f


@dataclass(frozen=True)
class Intervals:
    """Per-class feature intervals: ``low``/``high`` are (C, 4, 2) over (class, joint, feature)."""

    classes: tuple[str, ...]  # class labels, in order of first appearance in the fitted data
    low: np.ndarray  # (C, 4, 2) min over the class's demos of (mean, SD) per joint
    high: np.ndarray  # (C, 4, 2) max over the class's demos
    n_demos: tuple[int, ...]  # demonstrations each class was fitted on

    def __post_init__(self) -> None:
        c = len(self.classes)
        if c == 0 or len(set(self.classes)) != c:
            raise EvaluationError(f"field 'classes': must be non-empty and unique, got {list(self.classes)}")
        for name in ("low", "high"):
            a = getattr(self, name)
            if not isinstance(a, np.ndarray) or a.shape != (c, 4, 2) or not np.isfinite(a).all():
                raise EvaluationError(f"field '{name}': must be finite of shape ({c}, 4, 2)")
        if np.any(self.low > self.high):
            ci, j, f = np.argwhere(self.low > self.high)[0]
            raise EvaluationError(f"field 'low': {self.classes[ci]} {PLANAR_COLUMNS[j]} {FEATURES[f]} low "
                                  f"{self.low[ci, j, f]} > high {self.high[ci, j, f]}")
        if len(self.n_demos) != c:
            raise EvaluationError(f"field 'n_demos': {len(self.n_demos)} counts for {c} classes")

    @classmethod
    def fit(cls, angles_deg: np.ndarray, lengths: np.ndarray, labels: np.ndarray | list[str]) -> Intervals:
        """Min/max of each feature over each class's sequences (pass the training split only)."""
        feats = sequence_features(angles_deg, lengths)
        labels = np.asarray(labels).astype(str)
        if labels.shape != (feats.shape[0],):
            raise EvaluationError(f"field 'labels': shape {labels.shape} does not match {feats.shape[0]} sequences")
        classes = tuple(dict.fromkeys(labels.tolist()))
        low = np.stack([feats[labels == c].min(axis=0) for c in classes])
        high = np.stack([feats[labels == c].max(axis=0) for c in classes])
        return cls(classes, low, high, tuple(int((labels == c).sum()) for c in classes))

    def with_floor(self, floor: np.ndarray) -> Intervals:
        """The same intervals, each at least ``floor`` (4, 2) wide: a narrower one is widened symmetrically around its
        centre to that width (before any level's widening); wider ones are left exactly as they are."""
        floor = np.asarray(floor, dtype=np.float64)
        if floor.shape != (4, 2) or not np.isfinite(floor).all() or (floor < 0).any():
            raise EvaluationError(f"field 'floor': must be finite and >= 0 of shape (4, 2), got {floor.shape}")
        narrow = self.high - self.low < floor
        centre = (self.low + self.high) / 2
        return Intervals(self.classes, np.where(narrow, centre - floor / 2, self.low),
                         np.where(narrow, centre + floor / 2, self.high), self.n_demos)

    def index(self, label: str) -> int:
        """Row of ``label`` in low/high."""
        try:
            return self.classes.index(label)
        except ValueError:
            raise EvaluationError(f"field 'label': {label!r} has no intervals (classes {list(self.classes)})") from None

    def bounds(self, label: str, level: str | float) -> tuple[np.ndarray, np.ndarray]:
        """Widened (4, 2) low and high bounds of ``label`` at ``level``."""
        i = self.index(label)
        f = level_fraction(level)
        width = self.high[i] - self.low[i]
        return self.low[i] - f * width, self.high[i] + f * width

    def accepts_features(self, label: str, features: np.ndarray, level: str | float) -> np.ndarray:
        """(N, 4, 2) features -> (N,) bool: all 8 inside the widened intervals."""
        low, high = self.bounds(label, level)
        return ((features >= low) & (features <= high)).all(axis=(1, 2))

    def accepts(self, label: str, angles_deg: np.ndarray, lengths: np.ndarray, level: str | float) -> np.ndarray:
        """(N, T, 4) padded planar degrees -> (N,) bool verdicts at ``level``."""
        return self.accepts_features(label, sequence_features(angles_deg, lengths), level)

    def verdicts(self, label: str, angles_deg: np.ndarray, lengths: np.ndarray,
                 levels: Mapping[str, float] = LEVELS) -> dict[str, np.ndarray]:
        """Verdicts at several levels from one feature computation: {level: (N,) bool}."""
        feats = sequence_features(angles_deg, lengths)
        return {name: self.accepts_features(label, feats, f) for name, f in levels.items()}

    def sample_accuracy(self, label: str, angles_deg: np.ndarray, lengths: np.ndarray, level: str | float) -> float:
        """The paper's A_c: fraction of the N sequences accepted by ``label``'s intervals at ``level``."""
        return float(self.accepts(label, angles_deg, lengths, level).mean())

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: {"levels", "classes": {label: {"n_demos", joint: {"mean": [lo, hi], "sd": [lo, hi]}}}}."""
        return {
            "levels": dict(LEVELS),
            "classes": {
                c: {"n_demos": self.n_demos[i]} | {
                    joint: {feat: [float(self.low[i, j, f]), float(self.high[i, j, f])]
                            for f, feat in enumerate(FEATURES)}
                    for j, joint in enumerate(PLANAR_COLUMNS)
                }
                for i, c in enumerate(self.classes)
            },
        }

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any], source: str = "<dict>") -> Intervals:
        """Inverse of to_dict; errors name the source and the offending field."""
        classes = doc.get("classes") if isinstance(doc, Mapping) else None
        if not isinstance(classes, Mapping) or not classes:
            raise EvaluationError(f"{source}: field 'classes': missing or empty")
        low = np.zeros((len(classes), 4, 2))
        high = np.zeros_like(low)
        counts = []
        for i, (c, entry) in enumerate(classes.items()):
            where = f"classes.{c}"
            if not isinstance(entry, Mapping):
                raise EvaluationError(f"{source}: field '{where}': not a mapping")
            n = entry.get("n_demos")
            if not isinstance(n, int) or isinstance(n, bool) or n < 1:
                raise EvaluationError(f"{source}: field '{where}.n_demos': {n!r} is not a positive integer")
            counts.append(n)
            for j, joint in enumerate(PLANAR_COLUMNS):
                for f, feat in enumerate(FEATURES):
                    pair = entry.get(joint, {}).get(feat) if isinstance(entry.get(joint), Mapping) else None
                    ok = isinstance(pair, list) and len(pair) == 2 and all(
                        isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v) for v in pair)
                    if not ok or pair[0] > pair[1]:
                        raise EvaluationError(f"{source}: field '{where}.{joint}.{feat}': {pair!r} is not [low, high]")
                    low[i, j, f], high[i, j, f] = pair
        return cls(tuple(str(c) for c in classes), low, high, tuple(counts))


def flag_shares(flags: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """(N, T, K) bool flags and (N,) lengths -> (N, K) share of each sequence's valid frames with the flag set."""
    f = np.asarray(flags, dtype=bool)
    lens = np.asarray(lengths, dtype=np.int64)
    if f.ndim != 3 or lens.shape != (f.shape[0],) or (lens < 1).any() or (lens > f.shape[1]).any():
        raise EvaluationError(f"field 'flags': shape {f.shape} does not fit lengths {lens.shape}")
    valid = np.arange(f.shape[1])[None, :, None] < lens[:, None, None]
    return (f & valid).sum(axis=1) / lens[:, None]


@dataclass(frozen=True)
class ShareIntervals:
    """Beyond the paper: per class and flag channel (the forearm's side, the hand open), the min and max share of
    frames with the flag set over the training demonstrations, widened like `Intervals` at each level and by
    `SHARE_SLACK` more (a class whose demonstrations all share one value has an interval of width 0, where one
    frame of a 30-frame motion would decide)."""

    names: tuple[str, ...]  # one per flag channel, e.g. forearm, forearm, hand, hand (left, right)
    classes: tuple[str, ...]
    low: np.ndarray  # (C, K)
    high: np.ndarray  # (C, K)

    @classmethod
    def fit(cls, flags: np.ndarray, lengths: np.ndarray, labels: np.ndarray | list[str],
            names: tuple[str, ...]) -> ShareIntervals:
        """Min/max share of each flag over each class's sequences (pass the training split only)."""
        shares = flag_shares(flags, lengths)
        labels = np.asarray(labels).astype(str)
        if shares.shape[1] != len(names) or labels.shape != (shares.shape[0],):
            raise EvaluationError(f"field 'names': {len(names)} names for {shares.shape[1]} flags")
        classes = tuple(dict.fromkeys(labels.tolist()))
        return cls(tuple(names), classes, np.stack([shares[labels == c].min(axis=0) for c in classes]),
                   np.stack([shares[labels == c].max(axis=0) for c in classes]))

    def accepts(self, label: str, flags: np.ndarray, lengths: np.ndarray, level: str | float,
                name: str | None = None) -> np.ndarray:
        """(N,) bool: every flag's share (only those called ``name`` if given) inside the widened interval."""
        if label not in self.classes:
            raise EvaluationError(f"field 'label': {label!r} has no share intervals (classes {list(self.classes)})")
        i, f = self.classes.index(label), level_fraction(level)
        width = self.high[i] - self.low[i]
        shares = flag_shares(flags, lengths)
        slack = f * width + SHARE_SLACK + 1e-9
        inside = (shares >= self.low[i] - slack) & (shares <= self.high[i] + slack)
        keep = [k for k, n in enumerate(self.names) if name is None or n == name]
        return inside[:, keep].all(axis=1)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: {label: {"<name>_<k>": [lo, hi]}}."""
        return {c: {f"{n}_{k}": [float(self.low[i, k]), float(self.high[i, k])] for k, n in enumerate(self.names)}
                for i, c in enumerate(self.classes)}
