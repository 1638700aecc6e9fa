"""Forgetting across an incremental run, from learning-curve rows.

Curve-row format (produced by the teaching loop and the learner runs, consumed here and by
`evaluation.plots`): a list of dicts, one per presented demonstration, in presentation order:

- ``class`` (str): the class being taught when the row was recorded;
- ``demos_seen`` (int): demonstrations of that class presented so far (1, 2, ...);
- ``step`` (int): demonstrations presented so far over all classes (global, non-decreasing);
- ``robustness`` {label: {"difficult", "medium", "easy"}: float in [0, 1]}: Sample Accuracy of
  N = 100 prior samples per evaluated class (a label may be absent while it is not yet learned);
- ``diversity`` {label: float}: see `evaluation.diversity` (optional);
- ``coverage`` {label: int}, ``top_share`` {label: float}, ``novelty`` {label: float}: distinct nearest
  training demos of the samples, the largest share one takes, median distance to the nearest in degrees
  (see `evaluation.coverage`; optional);
- ``class_success`` {label: float}: Sample Accuracy of the test reconstructions (optional);
- ``test_loss`` {label: float}: loss on the class's test demonstrations (optional);
- ``train_rc``, ``train_kl`` (float): reconstruction and KL loss of the last update (optional).

The accuracy matrix R[i, j] is class i's robustness after finishing class j (the last row taught
on class j). Forgetting of a class (Avalanche style) is its best robustness minus its final one.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from evaluation.errors import EvaluationError
from evaluation.intervals import DEFAULT_LEVEL, LEVELS

REQUIRED_KEYS = ("class", "demos_seen", "step", "robustness")
PER_CLASS_KEYS = ("diversity", "coverage", "top_share", "novelty", "class_success", "test_loss")  # {label: float}
SCALAR_KEYS = ("train_rc", "train_kl")  # optional floats



def _number(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
        raise EvaluationError(f"{where}: {value!r} is not a finite number")
    return float(value)


def validate_rows(rows: Sequence[Mapping[str, Any]]) -> None:
    """Check every row against the format above; raises EvaluationError at the first problem."""
    if not rows:
        raise EvaluationError("curve rows: empty")
    last_step = -1
    for r, row in enumerate(rows):
        where = f"row {r}"
        missing = [k for k in REQUIRED_KEYS if k not in row]
        if missing:
            raise EvaluationError(f"{where}: field '{missing[0]}' missing")
        if not isinstance(row["class"], str) or not row["class"]:
            raise EvaluationError(f"{where}: field 'class': {row['class']!r} is not a label")
        for key in ("demos_seen", "step"):
            if isinstance(row[key], bool) or not isinstance(row[key], int) or row[key] < 0:
                raise EvaluationError(f"{where}: field '{key}': {row[key]!r} is not a non-negative integer")
        if row["step"] < last_step:
            raise EvaluationError(f"{where}: field 'step': {row['step']} decreases (previous {last_step})")
        last_step = row["step"]
        rob = row["robustness"]
        if not isinstance(rob, Mapping):
            raise EvaluationError(f"{where}: field 'robustness': not a mapping")
        for label, levels in rob.items():
            if not isinstance(levels, Mapping) or set(levels) != set(LEVELS):
                raise EvaluationError(f"{where}: field 'robustness.{label}': needs exactly {list(LEVELS)}")
            for lv, v in levels.items():
                if not 0.0 <= _number(v, f"{where}: field 'robustness.{label}.{lv}'") <= 1.0:
                    raise EvaluationError(f"{where}: field 'robustness.{label}.{lv}': {v!r} outside [0, 1]")
        for key in PER_CLASS_KEYS:
            if key in row:
                if not isinstance(row[key], Mapping):
                    raise EvaluationError(f"{where}: field '{key}': not a mapping")
                for label, v in row[key].items():
                    _number(v, f"{where}: field '{key}.{label}'")
        for key in SCALAR_KEYS:
            if key in row:
                _number(row[key], f"{where}: field '{key}'")


def _robustness(row: Mapping[str, Any], label: str, level: str) -> float:
    levels = row["robustness"].get(label)
    return float("nan") if levels is None else float(levels[level])


def accuracy_matrix(curve_rows: Sequence[Mapping[str, Any]], classes: Sequence[str],
                    level: str = DEFAULT_LEVEL) -> np.ndarray:
    """(C, C) R[i, j]: robustness of classes[i] after finishing classes[j]; NaN where not measured or not taught."""
    validate_rows(curve_rows)
    if level not in LEVELS:
        raise EvaluationError(f"field 'level': {level!r} is not one of {list(LEVELS)}")
    matrix = np.full((len(classes), len(classes)), np.nan)
    for j, taught in enumerate(classes):
        ends = [row for row in curve_rows if row["class"] == taught]
        if ends:
            matrix[:, j] = [_robustness(ends[-1], label, level) for label in classes]
    return matrix


def forgetting(curve_rows: Sequence[Mapping[str, Any]], classes: Sequence[str],
               level: str = DEFAULT_LEVEL) -> dict[str, float]:
    """Per taught class: best robustness (from its first taught row on) minus the last measured one."""
    validate_rows(curve_rows)
    if level not in LEVELS:
        raise EvaluationError(f"field 'level': {level!r} is not one of {list(LEVELS)}")
    out = {}
    for label in classes:
        first = next((r for r, row in enumerate(curve_rows) if row["class"] == label), None)
        if first is None:
            continue
        values = np.array([_robustness(row, label, level) for row in curve_rows[first:]])
        values = values[~np.isnan(values)]
        if values.size:
            out[label] = float(values.max() - values[-1])
    return out
