"""Feature intervals and Sample Accuracy: hand-made verdicts and the real dataset's pass/rejection rates."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from evaluation.errors import EvaluationError
from evaluation.features import sequence_features
from evaluation.intervals import LEVELS, Intervals
from pepper_sim.files.importers import load_icdl2022


def square(means: list[float], sds: list[float], t: int = 30) -> np.ndarray:
    """(t, 4) square wave per joint: mean and population SD exactly as given (t even)."""
    sign = np.where(np.arange(t) % 2 == 0, 1.0, -1.0)[:, None]
    return np.asarray(means)[None, :] + sign * np.asarray(sds)[None, :]


def padded(seqs: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    lengths = np.array([len(s) for s in seqs])
    out = np.zeros((len(seqs), lengths.max(), 4))
    for i, s in enumerate(seqs):
        out[i, : len(s)] = s
    return out, lengths


def test_features_of_hand_made_sequences() -> None:
    a, lengths = padded([square([1, 2, 3, 4], [0, 1, 2, 3], 10), square([-5, 0, 5, 50], [4, 4, 4, 4], 6)])
    f = sequence_features(a, lengths)
    assert f.shape == (2, 4, 2)
    np.testing.assert_allclose(f[0], [[1, 0], [2, 1], [3, 2], [4, 3]])
    np.testing.assert_allclose(f[1], [[-5, 4], [0, 4], [5, 4], [50, 4]])  # padding of sequence 1 ignored


@pytest.fixture()
def hand_made() -> Intervals:
    demos = [square([10] * 4, [5] * 4), square([20] * 4, [15] * 4), square([15] * 4, [10] * 4)]
    a, lengths = padded(demos)
    return Intervals.fit(a, lengths, ["a"] * 3)


@pytest.mark.parametrize(("means", "sds", "expected"), [
    ([15] * 4, [10] * 4, (True, True, True)),
    ([20] * 4, [15] * 4, (True, True, True)),  # bounds are inclusive
    ([15, 21, 15, 15], [10] * 4, (False, True, True)),  # 1.0 above a width of 10: inside 15 %
    ([15, 15, 22, 15], [10] * 4, (False, False, True)),  # 2.0 above: inside 25 % only
    ([15] * 4, [10, 10, 10, 3], (False, False, True)),  # SD 2.0 below
    ([15] * 4, [10, 10, 10, 2.4], (False, False, False)),
    ([7] * 4, [10] * 4, (False, False, False)),
])
def test_hand_made_verdicts(hand_made: Intervals, means: list, sds: list, expected: tuple) -> None:
    a, lengths = padded([square(means, sds)])
    got = tuple(bool(hand_made.accepts("a", a, lengths, level)[0]) for level in ("difficult", "medium", "easy"))
    assert got == expected
    verdicts = hand_made.verdicts("a", a, lengths)
    assert {k: bool(v[0]) for k, v in verdicts.items()} == dict(zip(LEVELS, expected, strict=True))


def test_bounds_widen_by_fraction_of_width(hand_made: Intervals) -> None:
    low, high = hand_made.bounds("a", "medium")
    np.testing.assert_allclose(low[:, 0], 8.5)
    np.testing.assert_allclose(high[:, 1], 16.5)
    low, high = hand_made.bounds("a", 0.5)
    np.testing.assert_allclose(low[:, 0], 5.0)


def test_errors_name_field_and_value(hand_made: Intervals) -> None:
    a, lengths = padded([square([15] * 4, [10] * 4)])
    with pytest.raises(EvaluationError, match=r"'label'.*'jump'"):
        hand_made.accepts("jump", a, lengths, "easy")
    with pytest.raises(EvaluationError, match=r"'level'.*'hard'"):
        hand_made.accepts("a", a, lengths, "hard")
    with pytest.raises(EvaluationError, match="lengths"):
        hand_made.accepts("a", a, np.array([31]), "easy")
    with pytest.raises(EvaluationError, match=r"classes\.a\.LElbowRoll\.sd"):
        doc = hand_made.to_dict()
        doc["classes"]["a"]["LElbowRoll"]["sd"] = [3.0, 1.0]
        Intervals.from_dict(doc)


def test_vectorised_verdicts_match_a_per_sample_loop(hand_made: Intervals) -> None:
    rng = np.random.default_rng(1)
    seqs = [square(rng.uniform(6, 24, 4), rng.uniform(2, 18, 4), int(rng.integers(2, 20)) * 2) for _ in range(200)]
    a, lengths = padded(seqs)
    for level in LEVELS:
        vec = hand_made.accepts("a", a, lengths, level)
        loop = [bool(hand_made.accepts("a", s[None], np.array([len(s)]), level)[0]) for s in seqs]
        assert vec.tolist() == loop and 0 < vec.sum() < len(seqs)


@pytest.fixture(scope="module")
def icdl(icdl_dir: Path):
    return load_icdl2022(icdl_dir)


@pytest.fixture(scope="module")
def fitted(icdl) -> Intervals:
    train = icdl.where(split="train")
    return Intervals.fit(train.angles_deg, train.lengths, train.labels)


def test_every_training_demo_passes_its_own_difficult_intervals(icdl, fitted: Intervals) -> None:
    assert fitted.classes == ("dance", "fly", "wave") and fitted.n_demos == (20, 20, 20)
    for label in fitted.classes:
        m = icdl.where(label=label, split="train")
        assert fitted.accepts(label, m.angles_deg, m.lengths, "difficult").all()


def test_test_split_pass_rates_are_reported(icdl, fitted: Intervals) -> None:
    rates = {}
    for label in fitted.classes:
        m = icdl.where(label=label, split="test")
        rates[label] = {lv: fitted.sample_accuracy(label, m.angles_deg, m.lengths, lv) for lv in LEVELS}
        assert rates[label]["difficult"] <= rates[label]["medium"] <= rates[label]["easy"]  # widening is monotone
    print("test-split pass rates:", json.dumps(rates))


def test_cross_class_rejection_at_medium(icdl, fitted: Intervals) -> None:
    for judge in fitted.classes:
        for other in fitted.classes:
            if other != judge:
                m = icdl.where(label=other)
                rejected = 1.0 - fitted.sample_accuracy(judge, m.angles_deg, m.lengths, "medium")
                assert rejected >= 0.9, (judge, other, rejected)


def test_round_trip_through_json(fitted: Intervals) -> None:
    back = Intervals.from_dict(json.loads(json.dumps(fitted.to_dict())))
    assert back.classes == fitted.classes and back.n_demos == fitted.n_demos
    assert np.array_equal(back.low, fitted.low) and np.array_equal(back.high, fitted.high)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 6), st.integers(1, 40), st.integers(0, 10_000))
def test_features_equal_numpy_on_the_valid_frames(n: int, t: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    lengths = rng.integers(1, t + 1, n)
    a = rng.uniform(-180, 180, (n, t, 4))  # padding deliberately not zero: it must be ignored
    f = sequence_features(a, lengths)
    for i in range(n):
        valid = a[i, : lengths[i]]
        np.testing.assert_allclose(f[i, :, 0], valid.mean(axis=0), atol=1e-9)
        np.testing.assert_allclose(f[i, :, 1], valid.std(axis=0), atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_wider_levels_never_reject_what_narrower_accept(seed: int) -> None:
    rng = np.random.default_rng(seed)
    demos = rng.normal(0, 30, (8, 20, 4))
    iv = Intervals.fit(demos, np.full(8, 20), ["c"] * 8)
    samples = demos[rng.integers(0, 8, 50)] * rng.uniform(0.7, 1.3, (50, 1, 4))
    v = iv.verdicts("c", samples, np.full(50, 20))
    assert not (v["difficult"] & ~v["medium"]).any() and not (v["medium"] & ~v["easy"]).any()


def test_the_noise_floor_widens_a_narrow_interval_and_leaves_wide_ones(hand_made: Intervals) -> None:
    # hand_made: means 10..20 (width 10), SDs 5..15 (width 10); one SD interval made 0.2 wide around 7.1
    low, high = hand_made.low.copy(), hand_made.high.copy()
    low[0, 3, 1], high[0, 3, 1] = 7.0, 7.2
    narrow = Intervals(hand_made.classes, low, high, hand_made.n_demos)
    floor = np.full((4, 2), 0.5)
    floored = narrow.with_floor(floor)
    assert floored.low[0, 3, 1] == pytest.approx(6.85) and floored.high[0, 3, 1] == pytest.approx(7.35)
    keep = np.ones((4, 2), bool)
    keep[3, 1] = False
    assert np.array_equal(floored.low[0][keep], low[0][keep]) and np.array_equal(floored.high[0][keep], high[0][keep])
    # the level widens the floored width: 0.5 + 2 x 0.15 x 0.5 at medium
    lo, hi = floored.bounds("a", "medium")
    assert hi[3, 1] - lo[3, 1] == pytest.approx(0.65)
    unfloored = narrow.with_floor(np.zeros((4, 2)))
    assert np.array_equal(unfloored.low, narrow.low) and np.array_equal(unfloored.high, narrow.high)
    # a sample 0.3 above the narrow interval's centre passes only with the floor
    sample = square([15, 15, 15, 15], [10, 10, 10, 7.4])[None]
    assert not narrow.accepts("a", sample, np.array([30]), "medium")[0]
    assert floored.accepts("a", sample, np.array([30]), "medium")[0]
    with pytest.raises(EvaluationError, match="field 'floor'"):
        narrow.with_floor(np.full((4, 2), -1.0))
