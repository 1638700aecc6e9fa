"""Continual-learning figures of one run from its accuracy matrix (`evaluation.forgetting.accuracy_matrix`).

R[i, j] is the robustness of the i-th class taught after the j-th experience (the j-th class finished), rows and
columns in the order taught. With T experiences (the definitions of Lopez-Paz & Ranzato 2017 and Avalanche):

- average accuracy after experience j: the mean of R[0..j, j] (the classes taught so far);
- forgetting: the mean over the classes taught before the last of max_{i <= l <= T-1} R[i, l] - R[i, T-1] (the best
  minus the final, never negative, as `evaluation.forgetting.forgetting` on the curve);
- backward transfer: the mean over the same classes of R[i, T-1] - R[i, i] (negative: forgetting).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from evaluation.errors import EvaluationError


def _square(matrix: Any) -> np.ndarray:
    r = np.asarray(matrix, dtype=float)
    if r.ndim != 2 or r.shape[0] != r.shape[1] or r.shape[0] == 0:
        raise EvaluationError(f"accuracy matrix: expected a non-empty square matrix, got shape {r.shape}")
    if np.isnan(r[np.triu_indices(len(r))]).any():
        raise EvaluationError("accuracy matrix: a class is not measured after an experience that followed it")
    return r


def average_accuracy(matrix: Any) -> list[float]:
    """Per experience j: the mean robustness of the classes taught up to and including j."""
    r = _square(matrix)
    return [float(r[: j + 1, j].mean()) for j in range(len(r))]


def continual_figures(matrix: Any) -> dict[str, Any]:
    """``average_accuracy`` (per experience), ``final_average_accuracy``, ``forgetting`` and ``backward_transfer``
    (None with a single class)."""
    r = _square(matrix)
    last = len(r) - 1
    acc = average_accuracy(r)
    if last == 0:
        return {"average_accuracy": acc, "final_average_accuracy": acc[-1], "forgetting": None,
                "backward_transfer": None}
    forgot = [float(r[i, i:].max() - r[i, last]) for i in range(last)]
    transfer = [float(r[i, last] - r[i, i]) for i in range(last)]
    return {"average_accuracy": acc, "final_average_accuracy": acc[-1], "forgetting": float(np.mean(forgot)),
            "backward_transfer": float(np.mean(transfer))}
