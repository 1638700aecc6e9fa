"""Average accuracy, forgetting and backward transfer from an accuracy matrix."""

from __future__ import annotations

import math

import pytest

from evaluation.continual import average_accuracy, continual_figures
from evaluation.errors import EvaluationError

NAN = math.nan


def test_figures_of_a_three_class_matrix() -> None:
    r = [[0.9, 0.5, 0.3],
         [NAN, 1.0, 0.8],
         [NAN, NAN, 0.7]]
    f = continual_figures(r)
    assert f["average_accuracy"] == pytest.approx([0.9, 0.75, 0.6])
    assert f["final_average_accuracy"] == pytest.approx(0.6)
    assert f["forgetting"] == pytest.approx(((0.9 - 0.3) + (1.0 - 0.8)) / 2)
    assert f["backward_transfer"] == pytest.approx(((0.3 - 0.9) + (0.8 - 1.0)) / 2)


def test_a_class_that_improves_later_is_not_forgotten() -> None:
    f = continual_figures([[0.4, 0.9], [NAN, 1.0]])
    assert f["forgetting"] == pytest.approx(0.0) and f["backward_transfer"] == pytest.approx(0.5)
    assert continual_figures([[0.8]]) == {"average_accuracy": [0.8], "final_average_accuracy": 0.8,
                                          "forgetting": None, "backward_transfer": None}


def test_malformed_matrices_are_refused() -> None:
    with pytest.raises(EvaluationError, match="square"):
        average_accuracy([[1.0, 0.5]])
    with pytest.raises(EvaluationError, match="not measured"):
        average_accuracy([[1.0, NAN], [NAN, NAN]])
