"""Accuracy matrix and forgetting from learning-curve rows (the format of evaluation.forgetting)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from evaluation.errors import EvaluationError
from evaluation.forgetting import accuracy_matrix, forgetting, validate_rows


def row(taught: str, demos: int, step: int, medium: dict[str, float]) -> dict:
    """A curve row whose three levels are medium - 0.1, medium, medium + 0.1 (clipped)."""
    return {
        "class": taught, "demos_seen": demos, "step": step,
        "robustness": {c: {"difficult": max(v - 0.1, 0.0), "medium": v, "easy": min(v + 0.1, 1.0)}
                       for c, v in medium.items()},
        "diversity": dict.fromkeys(medium, 0.9), "class_success": dict.fromkeys(medium, 0.5),
        "test_loss": dict.fromkeys(medium, 0.01), "train_rc": 0.02, "train_kl": 0.3,
    }


# naive-like run: wave is learned, then forgotten while fly is taught; dance never measured before taught
ROWS = [
    row("wave", 1, 1, {"wave": 0.2}),
    row("wave", 2, 2, {"wave": 0.9}),
    row("wave", 3, 3, {"wave": 0.8}),
    row("fly", 1, 4, {"wave": 0.5, "fly": 0.3}),
    row("fly", 2, 5, {"wave": 0.1, "fly": 0.7}),
    row("dance", 1, 6, {"wave": 0.0, "fly": 0.6, "dance": 0.4}),
]


def test_accuracy_matrix_takes_the_last_row_of_each_class() -> None:
    m = accuracy_matrix(ROWS, ["wave", "fly", "dance"])
    expected = np.array([[0.8, 0.1, 0.0], [np.nan, 0.7, 0.6], [np.nan, np.nan, 0.4]])
    np.testing.assert_allclose(m, expected, equal_nan=True)
    easy = accuracy_matrix(ROWS, ["wave", "fly", "dance"], level="easy")
    assert easy[0, 0] == pytest.approx(0.9)


def test_accuracy_matrix_of_an_untaught_class_is_nan() -> None:
    m = accuracy_matrix(ROWS, ["wave", "jump"])
    assert m[0, 0] == 0.8 and math.isnan(m[0, 1]) and math.isnan(m[1, 0])


def test_forgetting_is_best_minus_final() -> None:
    f = forgetting(ROWS, ["wave", "fly", "dance", "jump"])
    assert f == pytest.approx({"wave": 0.9, "fly": 0.1, "dance": 0.0})
    assert forgetting(ROWS, ["wave"], level="difficult")["wave"] == pytest.approx(0.8)


def test_no_forgetting_when_robustness_only_grows() -> None:
    rows = [row("a", i, i, {"a": i / 5}) for i in range(1, 6)]
    assert forgetting(rows, ["a"]) == {"a": 0.0}


@pytest.mark.parametrize(("change", "match"), [
    (lambda r: r.pop("step"), "field 'step' missing"),
    (lambda r: r.update(step=-1), "non-negative"),
    (lambda r: r.update(demos_seen=True), "demos_seen"),
    (lambda r: r["robustness"]["wave"].pop("easy"), "robustness.wave"),
    (lambda r: r["robustness"]["wave"].update(medium=1.5), r"outside \[0, 1\]"),
    (lambda r: r["robustness"]["wave"].update(medium=float("nan")), "finite"),
    (lambda r: r["test_loss"].update(wave="x"), "test_loss.wave"),
    (lambda r: r.update(train_kl=None), "train_kl"),
    (lambda r: r.update({"class": ""}), "class"),
])
def test_malformed_rows_name_row_and_field(change, match: str) -> None:
    rows = [row("wave", 1, 1, {"wave": 0.5}), row("wave", 2, 2, {"wave": 0.5})]
    change(rows[1])
    with pytest.raises(EvaluationError, match=match) as err:
        validate_rows(rows)
    assert "row 1" in str(err.value)


def test_steps_must_not_decrease_and_rows_must_exist() -> None:
    with pytest.raises(EvaluationError, match="decreases"):
        forgetting([row("a", 1, 2, {"a": 0.1}), row("a", 2, 1, {"a": 0.1})], ["a"])
    with pytest.raises(EvaluationError, match="empty"):
        accuracy_matrix([], ["a"])
    with pytest.raises(EvaluationError, match="level"):
        accuracy_matrix(ROWS, ["wave"], level="hard")
