"""The learner's configs: declarative field rules, errors naming source, field and value, removed switches, and the
per-strategy defaults resolved in one place."""

from __future__ import annotations

import json

import pytest

from vae.config import MAX_PARAMETERS, STRATEGIES, ModelConfig, StrategyConfig, TrainConfig, check_budget, resolve
from vae.errors import ConfigError, VaeError

SECTIONS = (ModelConfig, TrainConfig, StrategyConfig)


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_resolve_leaves_no_none_and_a_spelled_out_default_resolves_the_same(strategy: str) -> None:
    resolved = resolve(strategy)
    assert all(v is not None for cfg in resolved for v in cfg.to_dict().values())
    spelled = tuple(cls.from_dict(json.loads(json.dumps(cfg.to_dict()))) for cls, cfg in zip(SECTIONS, resolved,
                                                                                             strict=True))
    assert resolve(strategy, *spelled) == resolved == resolve(strategy, ModelConfig(), TrainConfig(), StrategyConfig())
    assert resolve(strategy, *resolved) == resolved


def test_resolved_values_per_strategy_and_optimiser() -> None:
    model, train, replay = resolve("class-specific")
    assert (model.latent_dim, train.repetitions, train.lr_decay_demos, train.output_lr_scale) == (12, 10, 1.0, 10.0)
    assert (train.betas, replay.retrain_repetitions) == ((0.0, 0.9), 10)
    model, train, replay = resolve("replay-after", train=TrainConfig(optimizer="adabelief", repetitions=3))
    assert (model.latent_dim, train.lr_decay_demos, train.output_lr_scale) == (16, 2.0, 6.0)
    assert (train.betas, replay.retrain_repetitions) == ((0.9, 0.999), 3)
    given = resolve("naive", ModelConfig(latent_dim=5), TrainConfig(betas=[0.5, 0.5], lr_decay_demos=0),
                    StrategyConfig(retrain_repetitions=7))
    assert (given[0].latent_dim, given[1].betas, given[1].lr_decay_demos, given[2].retrain_repetitions) == (
        5, (0.5, 0.5), 0, 7)
    assert [resolve(name)[1].beta for name in ("class-specific", "replay-continuous", "exemplar-replay", "joint")] == [
        1e-2, 1e-2, 1.0, 1.0]  # the baselines' KL weight
    assert resolve("joint", train=TrainConfig(beta=1e-2))[1].beta == 1e-2
    with pytest.raises(ConfigError, match="strategy: 'ewc' is not one of"):
        resolve("ewc")


def test_errors_name_the_source_the_field_and_the_value() -> None:
    with pytest.raises(ConfigError) as info:
        TrainConfig.from_dict({"lr": -1}, "learner.yaml: section 'train'")
    assert str(info.value) == ("learner.yaml: section 'train': TrainConfig.lr: -1 is invalid "
                               "(must be a finite number in (0.0, 10.0])")
    with pytest.raises(ConfigError, match=r"^run\.json: unknown field ModelConfig\.d_modle \(known: "):
        ModelConfig.from_dict({"d_modle": 32}, "run.json")
    with pytest.raises(ConfigError, match=r"^x: StrategyConfig must be a mapping, got list"):
        StrategyConfig.from_dict([1], "x")
    with pytest.raises(ConfigError, match=r"ModelConfig\.heads: 3 is invalid \(must divide d_model=64\)"):
        ModelConfig(heads=3)
    with pytest.raises(ConfigError, match=r"TrainConfig\.betas: \(0\.9, 1\.0\) is invalid \(must be 2 numbers in"):
        TrainConfig(betas=(0.9, 1.0))
    assert issubclass(ConfigError, VaeError) and issubclass(VaeError, ValueError)


def test_removed_switches_load_at_their_former_default_only() -> None:
    old = {"memory_tokens": 1, "pooling": "tokens", "encoder_conditioned": False, "d_model": 32}
    assert ModelConfig.from_dict(old) == ModelConfig(d_model=32)
    assert TrainConfig.from_dict({"free_bits": 0}) == TrainConfig()
    for section, key, value in ((ModelConfig, "pooling", "mean"), (ModelConfig, "memory_tokens", 4),
                                (ModelConfig, "encoder_conditioned", 0), (TrainConfig, "free_bits", 0.5)):
        removed = rf"^ckpt: {section.__name__}\.{key}: .* is invalid \(the setting was removed"
        with pytest.raises(ConfigError, match=removed):
            section.from_dict({key: value}, "ckpt")
    with pytest.raises(TypeError):
        ModelConfig(pooling="tokens")  # gone from the constructor


def test_a_stored_file_without_a_later_field_keeps_its_former_behaviour() -> None:
    assert ModelConfig.from_stored({"d_model": 32}) == ModelConfig(d_model=32, phase_spread=1.0)
    assert StrategyConfig.from_stored({}) == StrategyConfig(replay_weight=1.0, replay_classes=None)
    assert TrainConfig.from_stored({}).beta == 1e-2
    assert ModelConfig.from_stored({"phase_spread": 2.0}).phase_spread == 2.0  # a stored value wins
    assert ModelConfig.from_dict({}).phase_spread == ModelConfig().phase_spread != 1.0  # what a person writes
    assert ModelConfig.from_stored({}).phase_fit == ModelConfig().phase_fit == "template"
    with pytest.raises(ConfigError, match=r"^run: ModelConfig\.phase_fit: 'posterior' is invalid"):
        ModelConfig.from_dict({"phase_fit": "posterior"}, "run")


def test_sizes_beyond_the_memory_budget_are_refused_before_anything_is_built() -> None:
    with pytest.raises(ConfigError, match=r"ModelConfig\.d_model: 2048 is invalid \(with ff_size=8192 and layers=32"):
        ModelConfig(d_model=2048, ff_size=8192, layers=32, heads=4)
    assert ModelConfig(d_model=512, ff_size=2048, layers=2).parameters() <= MAX_PARAMETERS  # large, but within
    with pytest.raises(ConfigError, match=r"TrainConfig\.batch_size \* k_samples: 409,600,000 sequences at once"):
        resolve("naive", ModelConfig(), TrainConfig(batch_size=4096, k_samples=100_000))
    check_budget(ModelConfig(), 100, "n")
    with pytest.raises(ConfigError, match=r"-n: 10,000,000 sequences at once .* exceed the memory budget"):
        check_budget(ModelConfig(), 10_000_000, "-n")

