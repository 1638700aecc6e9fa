"""The one validation mechanism (`validation`): field rules, the package's own error naming source, field and value,
and a class that names no error refused."""

from __future__ import annotations

import json
from dataclasses import dataclass

import pytest

from vae.config import ModelConfig
from vae.errors import ConfigError, VaeError
from validation import (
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


def test_a_validated_class_must_name_its_package_error() -> None:
    with pytest.raises(TypeError, match="Unnamed: a Validated class names its package's ValueError subclass"):
        @dataclass(frozen=True)
        class Unnamed(Validated):
            size: int = checked(1, integer(1, 2))


def test_json_is_parsed_with_a_depth_cap_and_finite_numbers_only() -> None:
    assert parse_json('{"a": [1, 2.5, "x"]}', "f.json", VaeError) == {"a": [1, 2.5, "x"]}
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
    optional = {"n": int, "m?": str}  # a key ending in "?" may be absent, but is typed when present
    assert conforms({"n": 1}, optional) and conforms({"n": 1, "m": "x"}, optional)
    for bad in ({"n": 1, "m": 2}, {"m": "x"}, {"n": 1, "m?": "x"}, {"n": 1, "k": "x"}):
        assert not conforms(bad, optional), bad
    assert excerpt("x" * 10_000) == repr("x" * 56)[:57] + "..."
    assert excerpt(list(range(1000))) == "<list of 1000 items>"
    with pytest.raises(ConfigError) as info:
        ModelConfig(activation="y" * 1_000_000)
    assert len(str(info.value)) < 200
