"""The learner's configs: declarative field rules, errors naming source, field and value, removed switches, and the
per-strategy defaults resolved in one place."""

from __future__ import annotations

import json
from dataclasses import dataclass

import pytest

from vae.config import MAX_PARAMETERS, STRATEGIES, ModelConfig, StrategyConfig, TrainConfig, check_budget, resolve
from vae.errors import ConfigError, VaeError
from vae.validation import (
    REQUIRED,
    Rule,
    Validated,
    checked,
    choice,
    conforms,
    excerpt,
    integer,
    number,
    numbers,
    optional,
    parse_json,
)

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
    assert StrategyConfig.from_stored({}) == StrategyConfig(replay_weight=1.0)
    assert ModelConfig.from_stored({"phase_spread": 2.0}).phase_spread == 2.0  # a stored value wins
    assert ModelConfig.from_dict({}).phase_spread == ModelConfig().phase_spread != 1.0  # what a person writes


class SpecError(ValueError):
    """A package's own error type."""


def _seeds(value: object) -> bool:
    return isinstance(value, tuple | list) and bool(value) and all(isinstance(s, int) and s >= 0 for s in value)


def _few(value: object) -> bool:
    return isinstance(value, tuple | list) and len(value) <= 2


@dataclass(frozen=True)
class Spec(Validated):
    """A config of another package: its own error, a required field, a predicate and a rule across fields."""

    error = SpecError

    seeds: tuple[int, ...] = checked(REQUIRED, Rule(_seeds, "must be a non-empty list of integers >= 0", tuple))
    level: str = checked("medium", choice("easy", "medium"))
    count: int = checked(3, integer(1, 10))
    rate: float = checked(0.5, number(0.0, 1.0, low_open=True, high_open=True))
    pair: tuple[float, float] | None = checked(None, optional(numbers(2, -1.0, 1.0)))
    tags: tuple[str, ...] = checked((), Rule(_few, "must hold at most 2 tags", tuple))

    def check(self) -> None:
        self.require(self.count <= len(self.seeds) + 2, "count", f"must be at most {len(self.seeds) + 2}")


@pytest.mark.parametrize("field,value", [("level", "hard"), ("level", None), ("count", True), ("count", 2.0),
                                         ("count", 11), ("rate", 0.0), ("rate", 1.0), ("rate", float("nan")),
                                         ("rate", False), ("pair", (0.0,)), ("pair", (0.0, 2.0)), ("pair", "ab"),
                                         ("tags", ("a", "b", "c")), ("seeds", []), ("count", 4)])
def test_rules_refuse_bad_values_with_the_package_error(field: str, value: object) -> None:
    with pytest.raises(SpecError, match=rf"^spec\.yaml: Spec\.{field}: .* is invalid \(must "):
        Spec.from_dict({"seeds": [0], field: value}, "spec.yaml")


def test_rules_accept_good_values_normalise_tuples_and_require_required_fields() -> None:
    spec = Spec.from_dict({"seeds": [0, 1], "rate": 1e-9, "pair": [0, -1], "count": 4})
    assert spec.pair == (0.0, -1.0) and isinstance(spec.pair[0], float) and spec.tags == ()
    assert Spec.from_dict(json.loads(json.dumps(spec.to_dict()))) == spec
    with pytest.raises(SpecError, match=r"^<dict>: missing field Spec\.seeds$"):
        Spec.from_dict({})


def test_sizes_beyond_the_memory_budget_are_refused_before_anything_is_built() -> None:
    with pytest.raises(ConfigError, match=r"ModelConfig\.d_model: 2048 is invalid \(with ff_size=8192 and layers=32"):
        ModelConfig(d_model=2048, ff_size=8192, layers=32, heads=4)
    assert ModelConfig(d_model=512, ff_size=2048, layers=2).parameters() <= MAX_PARAMETERS  # large, but within
    with pytest.raises(ConfigError, match=r"TrainConfig\.batch_size \* k_samples: 409,600,000 sequences at once"):
        resolve("naive", ModelConfig(), TrainConfig(batch_size=4096, k_samples=100_000))
    check_budget(ModelConfig(), 100, "n")
    with pytest.raises(ConfigError, match=r"-n: 10,000,000 sequences at once .* exceed the memory budget"):
        check_budget(ModelConfig(), 10_000_000, "-n")


def test_json_is_parsed_with_a_depth_cap_and_finite_numbers_only() -> None:
    assert parse_json('{"a": [1, 2.5, "x"]}', "f.json") == {"a": [1, 2.5, "x"]}
    for text, says in [("[" * 100_000, "nested more than 64"), ("[" * 65 + "]" * 65, "nested more than 64"),
                       ("1e400", "beyond the float range"), ("[NaN]", "NaN is not a number"),
                       ("1" * 5000, "Exceeds the limit"), ("{", "line 1: Expecting")]:
        with pytest.raises(VaeError, match=says) as info:
            parse_json(text, "f.json", VaeError)
        assert str(info.value).startswith("f.json: not valid JSON (")


def test_structure_templates_and_excerpts() -> None:
    row = {"n": 1, "x": [0.5, 2], "by": {"a": "s"}}
    template = {"n": int, "x": [float], "by": {str: str}}
    assert conforms(row, template)
    for bad in ({**row, "n": True}, {**row, "x": [True]}, {**row, "by": {"a": 1}}, {"n": 1, "x": []}, [row]):
        assert not conforms(bad, template), bad
    assert excerpt("x" * 10_000) == repr("x" * 56)[:57] + "..."
    assert excerpt(list(range(1000))) == "<list of 1000 items>"
    with pytest.raises(ConfigError) as info:
        ModelConfig(activation="y" * 1_000_000)
    assert len(str(info.value)) < 200
