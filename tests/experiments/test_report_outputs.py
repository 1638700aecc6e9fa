"""What a run's report page says: the hints of the classes below their target only, and a legend per column."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from experiments.run.config import RunConfig
from experiments.run.outputs import column_legend, failed_classes, report_page, summary_table


def _class(reached: bool | None, medium: float) -> dict[str, Any]:
    return {"demos": 3, "reached_target": reached, "medium_at": {"S5": medium}, "medium_when_done": medium,
            "robustness": {"difficult": medium, "medium": medium, "easy": medium}, "executed_robustness": None,
            "executed_reachable": None, "diversity": 0.8, "coverage": 5, "top_share": 0.3, "novelty": 7.0,
            "novelty_real": 6.0, "class_success": 1.0, "test_loss": 1.0, "safety_rate": None, "forgetting": 0.0}


def _report(classes: dict[str, dict[str, Any]]) -> dict[str, Any]:
    return {"config": RunConfig().to_dict(), "judge": {"source": "synthetic"}, "plots": {}, "videos": {},
            "learner": {}, "summary": {"classes": classes, "demos_total": 9, "table": summary_table(classes)},
            "curve": [{"hint": {label: f"{label}: left elbow SD too low in 10 %" for label in classes}}]}


def test_hints_only_for_classes_below_their_target(tmp_path: Path) -> None:
    # wave reached its target and stayed; dance missed it; fly reached it but ended below it (forgotten)
    report = _report({"wave": _class(True, 0.95), "dance": _class(False, 0.6), "fly": _class(True, 0.7)})
    assert failed_classes(report) == ["dance", "fly"]
    page = report_page(report, tmp_path)
    assert page.hints == ["dance: left elbow SD too low in 10 %", "fly: left elbow SD too low in 10 %"]
    assert page.hints_note.startswith("Why these classes are below their target")
    passed = report_page(_report({"wave": _class(True, 0.95)}), tmp_path)
    assert passed.hints == [] and passed.hints_note.startswith("Every class ended at its target")


def test_every_column_of_the_summary_table_has_a_meaning() -> None:
    report = _report({"wave": _class(None, 0.95)})
    headers = [c.strip() for c in report["summary"]["table"].splitlines()[0].strip("|").split("|")]
    legend = column_legend(report["config"])
    assert set(headers) == set(legend)
    assert not any("real" in h for h in headers)  # the held-out demonstrations are synthetic by default
    assert f"{report['config']['n_samples']} class-conditioned samples" in legend["robustness d / m / e"]
