"""The seams between the learner and the metrics: the replay ``accept`` filter and the evaluation callback.

Arrays in, arrays out: ``vae`` never imports ``evaluation``. The filter judges normalised samples against
a class's intervals; the callback scores a strategy's samples, reconstructions and test loss.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from evaluation.coverage import spread
from evaluation.diversity import diversity
from evaluation.intervals import LEVELS, Intervals
from pepper_sim.motion_file import Motions
from vae.data import denormalize, normalize

# Class success (reconstructions of the test demos) is judged at this level; the paper does not say which.
CLASS_SUCCESS_LEVEL = "medium"


def make_accept(intervals: Intervals, level: str = "medium") -> Callable[[str, np.ndarray, np.ndarray], np.ndarray]:
    """``accept(label, x_norm (N, T, 4), lengths) -> bool (N,)``: samples inside the class's intervals at level."""
    def accept(label: str, x_norm: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        return intervals.accepts(label, denormalize(x_norm), np.asarray(lengths), level)
    return accept


def sequences_of(motions: Motions) -> list[np.ndarray]:
    """The valid frames of every sequence, normalised (degrees / 180)."""
    return [normalize(motions.sequence(i)) for i in range(len(motions))]


class LearnerEvaluator:
    """After a demonstration: robustness (3 levels), diversity, coverage and novelty of the samples, class success
    and test loss.

    ``reference`` holds the training demonstrations (diversity's yardstick); ``test`` the held-out ones
    (class success, test loss). Each class is judged on the samples ``strategy.sample(label, n, seed)``
    with the same seed every time, so successive rows differ only by what the model learned.
    """

    def __init__(self, intervals: Intervals, reference: Motions, test: Motions | None, *, n_samples: int = 100,
                 seed: int = 0) -> None:
        self.intervals = intervals
        self.n_samples = int(n_samples)
        self.seed = int(seed)
        self.reference = {c: reference.where(label=c) for c in reference.classes}
        self.test = {} if test is None else {c: test.where(label=c) for c in test.classes}
        self.test_seqs = {c: sequences_of(m) for c, m in self.test.items()}
        self.real = {c: self.real_figures(c) for c in self.test if c in self.reference and len(self.test[c]) > 1}

    def real_figures(self, label: str) -> dict[str, float]:
        """What the held-out real demonstrations of ``label`` score: the yardstick beside the samples' figures."""
        ref, test = self.reference[label], self.test[label]
        figures = spread(test.angles_deg, test.lengths, ref.angles_deg, ref.lengths)
        return {"diversity": diversity(test.angles_deg, test.lengths, ref.angles_deg, ref.lengths),
                "coverage": figures["coverage"], "top_share": figures["top_share"], "novelty": figures["novelty"],
                "medium": self.intervals.sample_accuracy(label, test.angles_deg, test.lengths, "medium")}

    def judge(self, label: str, x_norm: np.ndarray, lengths: np.ndarray) -> dict[str, float]:
        """Sample accuracy of normalised sequences at every level."""
        verdicts = self.intervals.verdicts(label, denormalize(x_norm), lengths, LEVELS)
        return {level: float(v.mean()) for level, v in verdicts.items()}

    def __call__(self, strategy: Any) -> dict[str, dict[str, Any]]:
        """Metrics of every class the strategy has learned: {robustness, diversity, coverage, top_share, novelty,
        class_success, test_loss}."""
        row: dict[str, dict[str, Any]] = {key: {} for key in ("robustness", "diversity", "coverage", "top_share",
                                                              "novelty", "class_success", "test_loss")}
        for label in strategy.classes:
            x, lengths = strategy.sample(label, self.n_samples, self.seed)
            row["robustness"][label] = self.judge(label, x, lengths)
            ref, deg = self.reference[label], denormalize(x)
            row["diversity"][label] = diversity(deg, lengths, ref.angles_deg, ref.lengths)
            figures = spread(deg, lengths, ref.angles_deg, ref.lengths)
            for key in ("coverage", "top_share", "novelty"):
                row[key][label] = figures[key]
            if label in self.test_seqs:
                rx, rl, terms = strategy.heldout(self.test_seqs[label], label)
                row["class_success"][label] = self.judge(label, rx, rl)[CLASS_SUCCESS_LEVEL]
                row["test_loss"][label] = terms["total"]
        return row
