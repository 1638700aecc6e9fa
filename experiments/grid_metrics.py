"""A train run's learning curve -> the figures a grid trial is judged by (S5/S10/S15/S20, final, forgetting).

Curve rows are the learning-curve format of `evaluation.forgetting`: one per presented demonstration, with
``class``, ``demos_seen``, ``robustness`` {label: {difficult, medium, easy}}, ``diversity``, ``coverage``,
``top_share``, ``novelty``, ``class_success`` and ``test_loss`` {label: float}. "S_k of class c" is the state after
the k-th demonstration of c: the last row of c with ``demos_seen <= k`` (None when c never got k demonstrations).
"""

from __future__ import annotations

import math
from typing import Any

from evaluation.forgetting import forgetting
from evaluation.intervals import LEVELS

CHECKPOINTS = (5, 10, 15, 20)
SAMPLE_FIGURES = ("diversity", "coverage", "top_share", "novelty")  # how the samples spread (evaluation.coverage)


def row_at(curve: list[dict[str, Any]], label: str, k: int) -> dict[str, Any] | None:
    """The curve row that holds class `label`'s state after its k-th demonstration, or None."""
    rows = [r for r in curve if r["class"] == label]
    if not rows or max(int(r["demos_seen"]) for r in rows) < k:
        return None
    before = [r for r in rows if int(r["demos_seen"]) <= k]
    return before[-1] if before else None


def class_figures(curve: list[dict[str, Any]], label: str) -> dict[str, Any]:
    """Per-class figures: robustness (3 levels), class success, diversity, coverage, top share, novelty, test loss at
    each S_k and at the end."""
    out: dict[str, Any] = {}
    for k in CHECKPOINTS:
        row = row_at(curve, label, k)
        out[f"S{k}"] = None if row is None else _figures(row, label)
    out["final"] = _figures(curve[-1], label) if label in curve[-1]["robustness"] else None
    return out


def summarize_curve(curve: list[dict[str, Any]], classes: list[str], level: str) -> dict[str, Any]:
    """A trial's summary: per-class figures, and the class means the results table shows (`level` robustness)."""
    if not curve:
        raise ValueError("learning curve is empty: the run presented no demonstration")
    if level not in LEVELS:
        raise ValueError(f"level {level!r} is not one of {sorted(LEVELS)}")
    per_class = {c: class_figures(curve, c) for c in classes}
    table: dict[str, float | None] = {}
    for name, lv in (("robustness", level), ("class_success", None), ("diversity", None)):
        for k in CHECKPOINTS:
            table[f"{name}_S{k}"] = _mean([_get(per_class[c][f"S{k}"], name, lv) for c in classes])
    for lv in LEVELS:
        table[f"final_robustness_{lv}"] = _mean([_get(per_class[c]["final"], "robustness", lv) for c in classes])
    table["final_class_success"] = _mean([_get(per_class[c]["final"], "class_success") for c in classes])
    for name in SAMPLE_FIGURES:
        table[f"final_{name}"] = _mean([_get(per_class[c]["final"], name) for c in classes])
    table["final_test_loss"] = _mean([_get(per_class[c]["final"], "test_loss") for c in classes])
    table["forgetting"] = _mean(list(forgetting(curve, classes, level).values()))
    return {"per_class": per_class, "table": table}


def _figures(row: dict[str, Any], label: str) -> dict[str, Any]:
    rob = row["robustness"].get(label)
    return {
        "robustness": None if rob is None else {lv: float(rob[lv]) for lv in LEVELS},
        "class_success": _opt(row.get("class_success", {}).get(label)),
        **{name: _opt(row.get(name, {}).get(label)) for name in SAMPLE_FIGURES},
        "test_loss": _opt(row.get("test_loss", {}).get(label)),
    }


def _get(fig: dict[str, Any] | None, name: str, level: str | None = None) -> float | None:
    if fig is None or fig.get(name) is None:
        return None
    return fig[name][level] if level is not None else fig[name]


def _opt(value: Any) -> float | None:
    return None if value is None or not math.isfinite(float(value)) else float(value)


def _mean(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return sum(vals) / len(vals) if vals else None
