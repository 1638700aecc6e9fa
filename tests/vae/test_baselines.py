"""The baselines exemplar-replay and joint: what they store, what each update trains on, memory and checkpoints."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.helpers.learner_data import SMALL_MODEL, SMALL_TRAIN, demos
from vae.config import BASELINES, ConfigError, StrategyConfig
from vae.strategies import Strategy, make_strategy


def _strategy(name: str, **strategy) -> Strategy:
    return make_strategy(name, SMALL_MODEL, SMALL_TRAIN, StrategyConfig(**strategy), seed=5)


def _rows_per_update(s: Strategy) -> list[list[int]]:
    """Record the class rows of every update's batch from now on."""
    trainer = s.learners[0].trainer
    rows: list[list[int]] = []
    original = trainer._update
    trainer._update = lambda batch: rows.append(batch["y"].tolist()) or original(batch)
    return rows


def test_exemplar_replay_stores_k_demos_per_class_and_replays_them() -> None:
    s = _strategy("exemplar-replay", exemplars_per_class=2, replay_ratio=2.0)
    wave = demos(0, 3)
    for d in wave:
        s.observe([d], "wave")
    assert [m.tolist() for m in s.memory["wave"]] == [d.tolist() for d in wave[:2]]  # the first k
    assert s.memory_bytes == sum(d.nbytes for d in wave[:2]) and s.snapshot is None
    rows = _rows_per_update(s)
    s.observe(demos(1, 1, offset=-0.3), "fly")
    assert rows == [[1, 0, 0]] * SMALL_TRAIN.repetitions  # the fly demo and 2 stored wave demos per update
    assert s.memory_bytes == sum(d.nbytes for d in wave[:2]) + demos(1, 1, offset=-0.3)[0].nbytes
    assert s.rehearse(["wave"], 3, demos(1, 1, offset=-0.3), "fly") == 3
    assert s.rehearse(["fly"], 3, demos(1, 1, offset=-0.3), "fly") == 0  # the class being taught is not rehearsed


def test_exemplar_replay_keeps_the_old_class_better_than_naive() -> None:
    """Real training: after a second, different class, the replayed class's samples stay nearer its demos."""
    wave, fly = demos(0, 4), demos(1, 4, offset=-0.3)
    errors = {}
    for name in ("naive", "exemplar-replay"):
        s = _strategy(name)
        for d in wave:
            s.observe([d], "wave")
        for d in fly:
            s.observe([d], "fly")
        x, _ = s.sample("wave", 16, seed=1)
        errors[name] = abs(float(x.mean(axis=(0, 1))[0]) - float(np.concatenate(wave)[:, 0].mean()))
    assert errors["exemplar-replay"] < errors["naive"]


def test_joint_trains_every_update_on_every_stored_demo_of_every_class() -> None:
    s = _strategy("joint")
    s.observe(demos(0, 1), "wave")
    rows = _rows_per_update(s)
    s.observe(demos(1, 1), "wave")
    s.observe(demos(2, 1, offset=-0.3), "fly")
    s.observe(demos(3, 1, offset=-0.3), "fly")
    reps = SMALL_TRAIN.repetitions
    assert rows == [[0, 0]] * reps + [[1, 0, 0]] * reps + [[1, 0, 0, 1]] * reps
    assert [len(m) for m in s.memory.values()] == [2, 2] and s.memory_bytes > 0


def test_exemplars_per_class_is_validated() -> None:
    assert BASELINES == ("exemplar-replay", "joint")
    with pytest.raises(ConfigError, match="exemplars_per_class: 0 is invalid"):
        StrategyConfig(exemplars_per_class=0)


@pytest.mark.parametrize("name", BASELINES)
def test_a_resumed_baseline_equals_an_uninterrupted_one(tmp_path: Path, name: str) -> None:
    plan = [("wave", 0), ("wave", 1), ("fly", 2), ("fly", 3), ("dance", 4)]

    def teach(s: Strategy, steps: list[tuple[str, int]]) -> list[dict[str, float]]:
        return [s.observe(demos(seed, 1, offset=0.1 * len(label)), label) for label, seed in steps]

    whole = _strategy(name, exemplars_per_class=1)
    expected = teach(whole, plan)
    first = _strategy(name, exemplars_per_class=1)
    part = teach(first, plan[:3])
    first.save(tmp_path / "ckpt")
    resumed = Strategy.load(tmp_path / "ckpt")
    assert type(resumed) is type(first) and resumed.memory_bytes == first.memory_bytes
    assert part + teach(resumed, plan[3:]) == expected
    for label in whole.classes:
        np.testing.assert_array_equal(resumed.sample(label, 8, seed=2)[0], whole.sample(label, 8, seed=2)[0])
