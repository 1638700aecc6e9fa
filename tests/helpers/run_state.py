"""A valid run state, as the session loop writes it, for tests of the run folder's readers."""

from __future__ import annotations

from typing import Any

from experiments.run.state import RunState

LEVELS = {"difficult": 0.5, "medium": 0.75, "easy": 1.0}


def curve_row(step: int, label: str = "wave", done: bool = False) -> dict[str, Any]:
    """One learning-curve row of ``label`` with every field the loop writes."""
    per_class = {label: 0.5}
    return {"step": step, "class": label, "demos_seen": step, "presented": 1, "robustness": {label: dict(LEVELS)},
            "diversity": dict(per_class), "coverage": dict(per_class), "top_share": dict(per_class),
            "novelty": dict(per_class), "class_success": dict(per_class), "test_loss": dict(per_class),
            "failures": {label: {}}, "hint": {label: "ok"}, "executed_robustness": {}, "executed_reachable": {},
            "safety_rate": {}, "safety": {}, "train_rc": 0.1, "train_kl": 0.2, "train_total": 0.3, "rehearsed": {},
            "class_done": done, "retrained": None}


def run_state(step: int = 1, label: str = "wave") -> RunState:
    """The state after ``step`` demonstrations of ``label``, the class not finished."""
    return RunState(step=step, demos_seen=step, curve=[curve_row(i, label) for i in range(1, step + 1)])
