"""Benchmark: judging 300 samples at the 3 tolerance levels, vectorised vs a per-sample Python loop.

Prints one JSON object. Budget: the vectorised path takes <= 5 ms for 300 samples x 3
levels. The baseline loop is measured in the same run, and both must give the same verdicts.
Uses the ICDL 2022 intervals when the shared data is present, else intervals fitted on synthetic demos.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable

import numpy as np

from evaluation.diversity import diversity
from evaluation.intervals import LEVELS, Intervals
from pepper_sim.files.importers import load_icdl2022
from pepper_sim.files.shared_data import icdl2022_dir

N_SAMPLES = 300
BUDGET_MS = 5.0
REPEATS = 30


def _demos() -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    root = icdl2022_dir()
    if root is not None:
        m = load_icdl2022(root).where(split="train")
        return m.angles_deg.astype(np.float64), m.lengths, m.labels, "icdl2022"
    rng = np.random.default_rng(0)
    t = np.arange(30)[None, :, None]
    phase = rng.uniform(0, 2 * np.pi, (60, 1, 4))
    x = rng.uniform(-60, 60, (60, 1, 4)) + rng.uniform(5, 40, (60, 1, 4)) * np.sin(0.6 * t + phase)
    return x, np.full(60, 30), np.repeat(["dance", "fly", "wave"], 20), "synthetic"


def _samples(x: np.ndarray, lengths: np.ndarray, labels: np.ndarray, label: str) -> tuple[np.ndarray, np.ndarray]:
    """300 noisy, rescaled copies of the class's demos: a mix of accepted and rejected samples."""
    rng = np.random.default_rng(1)
    idx = rng.choice(np.flatnonzero(labels == label), N_SAMPLES)
    scale = rng.uniform(0.8, 1.2, (N_SAMPLES, 1, 4))
    out = x[idx] * scale + rng.normal(0, 2.0, (N_SAMPLES, x.shape[1], 4))
    out[np.arange(x.shape[1])[None, :] >= lengths[idx][:, None]] = 0.0
    return out, lengths[idx]


def loop_verdicts(iv: Intervals, label: str, x: np.ndarray, lengths: np.ndarray) -> dict[str, list[bool]]:
    """The baseline: one sample at a time, features and the 8 comparisons per level in Python."""
    bounds = {lv: iv.bounds(label, lv) for lv in LEVELS}
    out: dict[str, list[bool]] = {lv: [] for lv in LEVELS}
    for i in range(len(lengths)):
        seq = x[i, : int(lengths[i])]
        feats = [(float(seq[:, j].mean()), float(seq[:, j].std())) for j in range(4)]
        for lv, (low, high) in bounds.items():
            ok = True
            for j in range(4):
                for f in range(2):
                    if not low[j, f] <= feats[j][f] <= high[j, f]:
                        ok = False
            out[lv].append(ok)
    return out


def _best_ms(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1000.0 * min(times)


def main() -> int:
    """Run the benchmark and print JSON; exit 1 if the verdicts differ or the budget is exceeded."""
    x, lengths, labels, source = _demos()
    iv = Intervals.fit(x, lengths, labels)
    label = iv.classes[0]
    samples, sample_lengths = _samples(x, lengths, labels, label)
    vec = iv.verdicts(label, samples, sample_lengths)
    loop = loop_verdicts(iv, label, samples, sample_lengths)
    same = all(vec[lv].tolist() == loop[lv] for lv in LEVELS)
    vec_ms = _best_ms(lambda: iv.verdicts(label, samples, sample_lengths), REPEATS)
    loop_ms = _best_ms(lambda: loop_verdicts(iv, label, samples, sample_lengths), max(3, REPEATS // 10))
    ref = labels == label
    div_ms = _best_ms(lambda: diversity(samples[:100], sample_lengths[:100], x[ref], lengths[ref]), 5)
    result = {
        "benchmark": "metrics",
        "source": source,
        "samples": N_SAMPLES,
        "levels": list(LEVELS),
        "vectorised_ms": round(vec_ms, 3),
        "loop_ms": round(loop_ms, 3),
        "speedup": round(loop_ms / vec_ms, 1),
        "budget_ms": BUDGET_MS,
        "within_budget": vec_ms <= BUDGET_MS,
        "verdicts_equal": same,
        "accepted_fraction": {lv: float(vec[lv].mean()) for lv in LEVELS},
        "diversity_100_samples_ms": round(div_ms, 3),
    }
    print(json.dumps(result))
    return 0 if same and result["within_budget"] else 1


if __name__ == "__main__":
    sys.exit(main())
