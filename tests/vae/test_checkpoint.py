"""Checkpoints: round trip, resume equals an uninterrupted run, atomic replacement, clear errors."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from tests.helpers.learner_data import SMALL_MODEL, SMALL_TRAIN, demos
from vae.config import StrategyConfig
from vae.errors import VaeError
from vae.strategies import Strategy, make_strategy


def _accept(label: str, x: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    return np.abs(x).max(axis=(1, 2)) < 5.0


def _strategy(name: str) -> Strategy:
    return make_strategy(name, SMALL_MODEL, SMALL_TRAIN, StrategyConfig(), accept=_accept, seed=7)


def _write_config(folder: Path, text: str, name: str = "config.json") -> None:
    """Replace config.json (or ``name``) and its manifest entry, as a deliberate edit would (so it reaches the
    parser)."""
    (folder / name).write_text(text)
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest[name] = hashlib.sha256((folder / name).read_bytes()).hexdigest()
    (folder / "manifest.json").write_text(json.dumps(manifest))


PLAN = [("wave", 0), ("wave", 1), ("fly", 2), ("fly", 3), ("dance", 4), ("dance", 5)]


def _teach(s: Strategy, steps: list[tuple[str, int]]) -> list[dict[str, float]]:
    out = []
    for label, seed in steps:
        out.append(s.observe(demos(seed, 1, offset=0.1 * len(label)), label))
        nxt = PLAN.index((label, seed)) + 1
        if nxt == len(PLAN) or PLAN[nxt][0] != label:
            out.append(s.end_class(label))
    return out


@pytest.mark.parametrize("name", ["class-specific", "naive", "replay-continuous", "replay-after"])
def test_resumed_run_equals_uninterrupted_run(tmp_path: Path, name: str) -> None:
    whole = _strategy(name)
    expected = _teach(whole, PLAN)
    first = _strategy(name)
    part = _teach(first, PLAN[:3])  # stop mid-class (replay-after holds stored demos, replay a snapshot)
    first.save(tmp_path / "ckpt")
    resumed = Strategy.load(tmp_path / "ckpt", accept=_accept)
    assert resumed.classes == first.classes and type(resumed) is type(first)
    assert part + _teach(resumed, PLAN[3:]) == expected
    for label in whole.classes:
        np.testing.assert_array_equal(resumed.sample(label, 8, seed=2)[0], whole.sample(label, 8, seed=2)[0])


def test_checkpoint_files_and_replacement(tmp_path: Path) -> None:
    s = _strategy("replay-continuous")
    _teach(s, PLAN[:3])
    target = tmp_path / "ckpt"
    s.save(target)
    assert sorted(p.name for p in target.iterdir()) == [
        "config.json", "manifest.json", "model.safetensors", "optimizer.safetensors", "state.json"]
    config = json.loads((target / "config.json").read_text())
    assert config["strategy"] == "replay-continuous" and config["model"]["latent_dim"] == 4
    state = json.loads((target / "state.json").read_text())
    assert state["classes"] == ["wave", "fly"]
    _teach(s, PLAN[3:4])
    s.save(target)  # overwrite in place: no leftovers beside it
    assert [p.name for p in tmp_path.iterdir()] == ["ckpt"]
    assert Strategy.load(target).learners[0].lengths[1] == s.learners[0].lengths[1]


def _saved(tmp_path: Path) -> Path:
    s = _strategy("naive")
    _teach(s, PLAN[:2])
    return s.save(tmp_path / "ckpt")


def test_corrupted_weights_are_detected(tmp_path: Path) -> None:
    path = _saved(tmp_path)
    weights = path / "model.safetensors"
    weights.write_bytes(weights.read_bytes()[:-100])
    with pytest.raises(VaeError, match=r"model\.safetensors.*checksum"):
        Strategy.load(path)


def test_missing_file_is_named(tmp_path: Path) -> None:
    path = _saved(tmp_path)
    (path / "optimizer.safetensors").unlink()
    with pytest.raises(VaeError, match=r"optimizer\.safetensors.*missing"):
        Strategy.load(path)
    with pytest.raises(VaeError, match="not found"):
        Strategy.load(tmp_path / "nowhere")


def test_config_that_does_not_match_the_weights_is_refused(tmp_path: Path) -> None:
    path = _saved(tmp_path)
    config = json.loads((path / "config.json").read_text())
    config["model"]["d_model"] = 32
    (path / "config.json").write_text(json.dumps(config))
    with pytest.raises(VaeError, match=r"config\.json: checksum mismatch"):  # an edit is never used silently
        Strategy.load(path)
    _write_config(path, json.dumps(config))
    with pytest.raises(VaeError, match=r"does not match config\.json.*size mismatch"):
        Strategy.load(path)


def test_invalid_config_value_names_file_and_field(tmp_path: Path) -> None:
    path = _saved(tmp_path)
    config = json.loads((path / "config.json").read_text())
    config["train"]["lr"] = -1
    _write_config(path, json.dumps(config))
    with pytest.raises(VaeError, match=r"config\.json.*TrainConfig\.lr"):
        Strategy.load(path)
    _write_config(path, "{not json")
    with pytest.raises(VaeError, match="not valid JSON"):
        Strategy.load(path)


def test_moving_average_is_saved_and_required(tmp_path: Path) -> None:
    path = _saved(tmp_path)
    loaded = Strategy.load(path, accept=_accept)
    x, _ = loaded.sample("wave", 3, seed=1)
    assert loaded.learners[0].trainer.average is not None
    config = json.loads((path / "config.json").read_text())
    config["train"]["ema_decay"] = 0.0  # the weights then sample: they differ from the average
    _write_config(path, json.dumps(config))
    plain = Strategy.load(path, accept=_accept)
    assert not np.allclose(plain.sample("wave", 3, seed=1)[0], x)
    s = make_strategy("naive", SMALL_MODEL, dataclasses.replace(SMALL_TRAIN, ema_decay=0.0), seed=7)
    s.observe(demos(0, 1), "wave")
    saved = s.save(tmp_path / "plain")
    config = json.loads((saved / "config.json").read_text())
    config["train"]["ema_decay"] = 0.9  # an average the weights file does not hold
    _write_config(saved, json.dumps(config))
    with pytest.raises(VaeError, match=r"does not match config\.json"):
        Strategy.load(saved)


def test_a_checkpoint_of_the_earlier_layout_loads_and_resumes_identically(tmp_path: Path) -> None:
    """Earlier checkpoints spell out the removed switches at their defaults, leave betas and retrain_repetitions
    unset and have unnamed optimiser groups."""
    whole = _strategy("replay-after")
    expected = _teach(whole, PLAN)
    first = _strategy("replay-after")
    part = _teach(first, PLAN[:3])
    path = first.save(tmp_path / "ckpt")
    config = json.loads((path / "config.json").read_text())
    config["model"].update(memory_tokens=1, pooling="tokens", encoder_conditioned=False)
    config["train"].update(free_bits=0.0, betas=None)
    config["strategy_config"]["retrain_repetitions"] = None
    _write_config(path, json.dumps(config))
    state = json.loads((path / "state.json").read_text())
    for group in state["learners"][0]["optimizer"]["param_groups"]:
        del group["name"]
    _write_config(path, json.dumps(state), "state.json")
    resumed = Strategy.load(path, accept=_accept)
    assert [g["name"] for g in resumed.learners[0].trainer.optimizer.param_groups] == [
        "body", "output", "class0", "class1"]
    assert part + _teach(resumed, PLAN[3:]) == expected
    config["model"]["pooling"] = "mean"
    _write_config(path, json.dumps(config))
    with pytest.raises(VaeError, match=r"config\.json: model: ModelConfig\.pooling: 'mean' is invalid"):
        Strategy.load(path)


def test_a_checkpoint_written_before_the_phase_spread_and_replay_weight_keeps_their_former_values(
        tmp_path: Path) -> None:
    former = dataclasses.replace(SMALL_MODEL, phase_spread=1.0)
    s = make_strategy("replay-continuous", former, SMALL_TRAIN, StrategyConfig(replay_weight=1.0), accept=_accept,
                      seed=7)
    _teach(s, PLAN[:3])
    path = s.save(tmp_path / "ckpt")
    config = json.loads((path / "config.json").read_text())
    del config["model"]["phase_spread"], config["strategy_config"]["replay_weight"]
    _write_config(path, json.dumps(config))
    loaded = Strategy.load(path, accept=_accept)
    assert (loaded.model_cfg.phase_spread, loaded.strategy_cfg.replay_weight) == (1.0, 1.0)
    assert np.array_equal(loaded.sample("wave", 8, seed=2)[0], s.sample("wave", 8, seed=2)[0])
