"""Learning-curve regression on the real ICDL 2022 data at the default configuration, seed 0.

Thresholds sit just below what was measured (same seed => same numbers on CPU; the margin absorbs other
CPUs / BLAS builds). Measured (seed 0, medium robustness at S5/S10/S15/S20):
class-specific dance 1.00/1.00/1.00/1.00, fly 1.00/1.00/1.00/1.00, wave 0.15/1.00/1.00/1.00;
naive: dance 0.99/1.00/1.00/1.00, fly 1.00/1.00/1.00/1.00, wave 0.24/1.00/1.00/1.00, final 0.00/0.00/1.00;
replay-continuous: dance (first class, nothing to replay yet) exactly as naive; fly 1.00/1.00/1.00/1.00,
wave 0.00/0.87/1.00/0.96, final 1.00/1.00/0.96, forgetting 0.00/0.00/0.04;
replay-after: final 1.00/1.00/0.99, forgetting 0.00/0.00/0.01.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from evaluation.forgetting import validate_rows
from experiments.train_run import run_training
from pepper_sim.importers import load_icdl2022
from pepper_sim.motion_file import Motions

pytestmark = pytest.mark.slow
CLASSES = ["dance", "fly", "wave"]


@pytest.fixture(scope="module")
def data(icdl_dir: Path) -> Motions:
    return load_icdl2022(icdl_dir)


@pytest.fixture(scope="module")
def naive(data: Motions) -> dict:
    return run_training(data, "naive", classes=CLASSES, seed=0)


def _at(report: dict) -> dict[str, dict[str, float]]:
    return report["summary"]["medium_at"]


def _final(report: dict) -> dict[str, float]:
    return {c: v["robustness"]["medium"] for c, v in report["summary"]["final"].items()}


def test_class_specific_reaches_the_measured_curve(data: Motions) -> None:
    report = run_training(data, "class-specific", classes=CLASSES, seed=0)
    validate_rows(report["curve"])
    at = _at(report)
    expected = {"dance": {"S5": 0.95, "S10": 0.95, "S15": 0.95, "S20": 0.95},
                "fly": {"S5": 0.95, "S10": 0.95, "S15": 0.95, "S20": 0.95},
                "wave": {"S10": 0.95, "S15": 0.95, "S20": 0.95}}
    for label, floors in expected.items():
        for milestone, floor in floors.items():
            assert at[label][milestone] >= floor, (label, milestone, at[label])
    values = [v for label in CLASSES for v in at[label].values()]
    assert np.mean(values) >= 0.9  # measured 0.93
    # each class is sampled from its own VAE: teaching fly and wave leaves dance's samples untouched
    later = [row["robustness"]["dance"] for row in report["curve"][20:]]
    assert all(r == later[0] for r in later)


def test_naive_learns_each_class_then_forgets_it(naive: dict) -> None:
    at = _at(naive)
    for label in CLASSES:
        assert max(at[label].values()) >= 0.95, (label, at[label])
        assert at[label]["S10"] >= 0.95, (label, at[label])  # measured 1.00
    final = _final(naive)
    assert final["dance"] <= 0.05 and final["fly"] <= 0.05  # the collapse the paper reports
    assert final["wave"] >= 0.95
    assert naive["summary"]["forgetting"]["dance"] >= 0.9
    matrix = np.array(naive["summary"]["accuracy_matrix"], dtype=float)
    assert matrix[0, 0] >= 0.9 and matrix[0, 2] <= 0.05  # dance after dance (1.00) vs after wave (0.00)


def test_replay_continuous_keeps_every_class(data: Motions, naive: dict) -> None:
    report = run_training(data, "replay-continuous", classes=CLASSES, seed=0)
    curve, base = report["curve"], naive["curve"]
    assert curve[:20] == base[:20]  # the first class trains exactly like naive (nothing to replay yet)
    assert curve[20:] != base[20:]  # from the second class on, the replayed samples change the updates
    at = _at(report)
    assert at["fly"]["S10"] >= 0.95 and at["wave"]["S15"] >= 0.95  # measured 1.00, 1.00
    final = _final(report)
    assert final["dance"] >= 0.95 and final["fly"] >= 0.95 and final["wave"] >= 0.9  # measured 1.00, 1.00, 0.96
    assert max(report["summary"]["forgetting"].values()) <= 0.05  # measured 0.04 (naive: 1.00)


def test_replay_after_ends_like_replay_continuous(data: Motions) -> None:
    report = run_training(data, "replay-after", classes=CLASSES, seed=0)
    final = _final(report)
    assert min(final.values()) >= 0.95, final  # measured 1.00, 1.00, 0.99
    assert max(report["summary"]["forgetting"].values()) <= 0.05  # measured 0.01
