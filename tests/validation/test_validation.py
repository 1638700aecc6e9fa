"""The one validation mechanism (`validation`): field rules, the package's own error naming source, field and value,
and a class that names no error refused."""

from __future__ import annotations

import json
from dataclasses import dataclass

import pytest

from validation import REQUIRED, Rule, Validated, checked, choice, integer, number, numbers, optional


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
