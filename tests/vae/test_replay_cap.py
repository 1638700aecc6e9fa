"""The replay budget: at most ``StrategyConfig.replay_classes`` old classes per update, in rotation."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from tests.helpers.learner_data import SMALL_MODEL, SMALL_TRAIN, demos
from vae.config import ConfigError, StrategyConfig
from vae.errors import VaeError
from vae.strategies import Strategy, make_strategy

OFFSETS = (0.3, -0.3, 0.0, 0.15, -0.15, 0.45)  # one still-joint offset per class, so the classes differ


def _taught(name: str, n_classes: int, cap: int | None) -> Strategy:
    """A strategy that has learned ``n_classes`` classes c0, c1, ... (one demonstration each)."""
    s = make_strategy(name, SMALL_MODEL, SMALL_TRAIN, StrategyConfig(replay_classes=cap), seed=3)
    for k in range(n_classes):
        s.observe(demos(k, 1, offset=OFFSETS[k]), f"c{k}")
        s.end_class(f"c{k}")
    return s


def _replayed_labels(s: Strategy, updates: int) -> list[list[str]]:
    with s.learners[0].trainer.rng.active():
        return [s.replayed(1)[1] for _ in range(updates)]


@pytest.mark.parametrize("name", ["replay-continuous", "exemplar-replay"])
def test_with_at_most_cap_old_classes_the_replay_is_the_uncapped_one_bit_for_bit(name: str) -> None:
    capped, uncapped = _taught(name, 4, 3), _taught(name, 4, None)  # 3 old classes while c3 trained
    np.testing.assert_array_equal(capped.sample("c0", 6, seed=1)[0], uncapped.sample("c0", 6, seed=1)[0])
    with capped.learners[0].trainer.rng.active():
        a = capped.replayed(1)
    with uncapped.learners[0].trainer.rng.active():
        b = uncapped.replayed(1)
    assert a[1] == b[1] == ["c0", "c1", "c2"] and a[2] == b[2]
    for x, y in zip(a[0], b[0], strict=True):
        np.testing.assert_array_equal(x, y)
    assert capped.replay_turn == 0  # the rotation never moved


@pytest.mark.parametrize("name", ["replay-continuous", "exemplar-replay"])
def test_more_old_classes_replay_at_most_cap_per_update_and_every_one_in_turn(name: str, tmp_path) -> None:
    s = _taught(name, 6, 2)  # 5 old classes while c5 trains
    assert s.replay_turn == 3 * SMALL_TRAIN.repetitions  # the updates of c3, c4 and c5 (more than 2 old classes)
    rounds = _replayed_labels(s, 6)
    assert all(len(labels) <= 2 and len(set(labels)) == len(labels) for labels in rounds)
    for start in range(len(rounds) - 2):  # ceil(5 / 2) = 3 updates replay every old class
        assert set().union(*rounds[start:start + 3]) == {f"c{k}" for k in range(5)}
    assert rounds[:3] == [["c2", "c3"], ["c0", "c4"], ["c1", "c2"]]  # turns 6, 7, 8: rows 2u, 2u + 1 modulo 5
    # the rotation is part of the checkpoint: a resumed learner goes on where it stopped
    s.save(tmp_path / "learner")
    resumed = Strategy.load(tmp_path / "learner")
    assert resumed.replay_turn == s.replay_turn == 12
    assert _replayed_labels(resumed, 2) == _replayed_labels(s, 2)


def test_the_cap_is_validated_and_old_checkpoints_replay_every_class() -> None:
    with pytest.raises(ConfigError, match="replay_classes"):
        StrategyConfig(replay_classes=0)
    assert StrategyConfig().replay_classes == 3
    assert StrategyConfig.from_stored({"replay_ratio": 1.0}, "state.json").replay_classes is None


def test_a_checkpoint_with_a_bad_rotation_turn_is_refused_naming_the_field(tmp_path) -> None:
    s = _taught("replay-continuous", 2, 1)
    folder = s.save(tmp_path / "learner")
    state = json.loads((folder / "state.json").read_text())
    state["extra"]["replay_turn"] = -4
    (folder / "state.json").write_text(json.dumps(state))
    manifest = json.loads((folder / "manifest.json").read_text())  # a consistent folder, a bad value
    manifest["state.json"] = hashlib.sha256((folder / "state.json").read_bytes()).hexdigest()
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(VaeError, match=r"field 'extra\.replay_turn': -4 is not a non-negative integer"):
        Strategy.load(folder)
