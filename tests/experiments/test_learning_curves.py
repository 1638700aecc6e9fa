"""Learning-curve regression on the real ICDL 2022 data at the default configuration, seed 0.

Thresholds sit just below what was measured (same seed => same numbers on CPU; the margin absorbs other
CPUs / BLAS builds). Measured (seed 0, medium robustness at S5/S10/S15/S20):
class-specific dance 1.00/1.00/1.00/1.00, fly 1.00/1.00/1.00/1.00, wave 0.74/0.90/0.92/0.98; final diversity
0.90/0.94/0.65, coverage 8/9/9 of 20 training demos (top share 0.22/0.31/0.25), novelty 8.1/5.8/6.2 deg;
naive: S10 1.00/1.00/0.91, final 0.00/0.00/0.98;
replay-continuous: dance (first class, nothing to replay yet) exactly as naive; fly 1.00/1.00/1.00/1.00,
wave 0.94/0.97/1.00/1.00, final 1.00/1.00/1.00, forgetting 0.00/0.00/0.00; final diversity 0.84/0.87/0.73,
coverage 9/9/9 (top share 0.24/0.32/0.27), novelty 8.5/6.0/6.8 deg;
replay-after: final 1.00/1.00/0.96, forgetting 0.00/0.00/0.04.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from evaluation.forgetting import validate_rows
from tests.helpers.train_runs import train_report

pytestmark = pytest.mark.slow
CLASSES = ["dance", "fly", "wave"]


@pytest.fixture(scope="module")
def run(icdl_dir: Path, tmp_path_factory: pytest.TempPathFactory):
    """Train a strategy on the real data, seed 0, into a fresh run folder."""
    def train(strategy: str) -> dict:
        return train_report(icdl_dir, strategy, tmp_path_factory.mktemp(strategy) / "run", classes=CLASSES, seed=0)
    return train


@pytest.fixture(scope="module")
def naive(run) -> dict:
    return run("naive")


def _at(report: dict) -> dict[str, dict[str, float]]:
    return {c: v["medium_at"] for c, v in report["summary"]["classes"].items()}


def _final(report: dict) -> dict[str, float]:
    return {c: v["robustness"]["medium"] for c, v in report["summary"]["classes"].items()}


def _spread_at_least(report: dict, diversity: tuple[float, ...], novelty: tuple[float, ...],
                     top_share: float) -> None:
    """The final samples vary (diversity), spread over >= 7 training demos with none nearest to more than
    ``top_share`` of them, and copy none (novelty, degrees): floors per class in CLASSES order."""
    final = report["summary"]["classes"]
    for label, div, nov in zip(CLASSES, diversity, novelty, strict=True):
        f = final[label]
        assert f["diversity"] >= div and f["novelty"] >= nov, (label, f)
        assert f["coverage"] >= 7 and f["top_share"] <= top_share, (label, f)


def test_class_specific_reaches_the_measured_curve(run) -> None:
    report = run("class-specific")
    validate_rows(report["curve"])
    at = _at(report)
    expected = {"dance": {"S5": 0.95, "S10": 0.95, "S15": 0.95, "S20": 0.95},
                "fly": {"S5": 0.95, "S10": 0.95, "S15": 0.95, "S20": 0.95},
                "wave": {"S10": 0.88, "S15": 0.9, "S20": 0.95}}
    for label, floors in expected.items():
        for milestone, floor in floors.items():
            assert at[label][milestone] >= floor, (label, milestone, at[label])
    values = [v for label in CLASSES for v in at[label].values()]
    assert np.mean(values) >= 0.95  # measured 0.97
    _spread_at_least(report, diversity=(0.85, 0.9, 0.6), novelty=(7.5, 5.5, 6.0), top_share=0.35)
    # each class is sampled from its own VAE: teaching fly and wave leaves dance's samples untouched
    later = [row["robustness"]["dance"] for row in report["curve"][20:]]
    assert all(r == later[0] for r in later)


def test_naive_learns_each_class_then_forgets_it(naive: dict) -> None:
    at = _at(naive)
    for label in CLASSES:
        assert max(at[label].values()) >= 0.95, (label, at[label])
        assert at[label]["S10"] >= 0.88, (label, at[label])  # measured 1.00 / 1.00 / 0.91
    final = _final(naive)
    assert final["dance"] <= 0.05 and final["fly"] <= 0.05  # the collapse the paper reports
    assert final["wave"] >= 0.95
    assert naive["summary"]["forgetting"]["dance"] >= 0.9
    matrix = np.array(naive["accuracy_matrix"]["robustness"], dtype=float)
    assert matrix[0, 0] >= 0.9 and matrix[0, 2] <= 0.05  # dance after dance (1.00) vs after wave (0.00)


def test_replay_continuous_keeps_every_class(run, naive: dict) -> None:
    report = run("replay-continuous")
    curve, base = report["curve"], naive["curve"]
    assert curve[:20] == base[:20]  # the first class trains exactly like naive (nothing to replay yet)
    assert curve[20:] != base[20:]  # from the second class on, the replayed samples change the updates
    at = _at(report)
    assert at["fly"]["S10"] >= 0.95 and at["wave"]["S10"] >= 0.95  # measured 1.00, 0.97
    final = _final(report)
    assert final["dance"] >= 0.97 and final["fly"] >= 0.97 and final["wave"] >= 0.97  # measured 1.00, 1.00, 1.00
    assert max(report["summary"]["forgetting"].values()) <= 0.03  # measured 0.00 (naive: 1.00)
    _spread_at_least(report, diversity=(0.8, 0.8, 0.68), novelty=(8.0, 5.5, 6.5), top_share=0.35)


def test_replay_after_ends_like_replay_continuous(run) -> None:
    report = run("replay-after")
    final = _final(report)
    assert min(final.values()) >= 0.94, final  # measured 1.00, 1.00, 0.96
    assert max(report["summary"]["forgetting"].values()) <= 0.06  # measured 0.04 (wave)
