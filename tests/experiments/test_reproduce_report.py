"""paper_comparison.md's verdicts on hand-made aggregates whose answers are known."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from experiments.reproduce.report import (
    first_reaching,
    old_class_robustness,
    robustness_across_next,
    write_paper_comparison,
)

LEVELS = ("difficult", "medium", "easy")


def _stat(v: float | None) -> dict[str, float] | None:
    return None if v is None else {"mean": v, "std": 0.0, "n": 1}


def _class(xs: list[int], medium: list[float], end: int, easy: list[float] | None = None) -> dict[str, Any]:
    """One class's aggregate: a curve (same values at difficult/medium, `easy` if given) and its S_k points."""
    easy = easy or medium
    series = {"difficult": medium, "medium": medium, "easy": easy}
    curve = {"x": xs, "robustness": {lv: {"mean": series[lv], "std": [0.0] * len(xs)} for lv in LEVELS},
             "test_loss": {"mean": [0.1] * len(xs), "std": [0.0] * len(xs)}}
    at = dict(zip(xs, medium, strict=True))
    points = {}
    for k in (5, 10, 15, 20, "final"):
        x = xs[-1] if k == "final" else xs[0] - 1 + k
        v = at.get(x)
        points[k if k == "final" else f"S{k}"] = None if v is None else {
            "robustness": {lv: _stat(v) for lv in LEVELS}, "class_success": _stat(0.5),
            "diversity": _stat(0.8), "test_loss": _stat(0.1)}
    return {"points": points, "curve": curve, "end": end}


def _single(medium: list[float], easy: list[float] | None = None) -> dict[str, Any]:
    return {"seeds": [0], "classes": {"dance": _class(list(range(1, len(medium) + 1)), medium, len(medium), easy)}}


def _naive(kept: float) -> dict[str, Any]:
    """Two classes of 20 demos; the first is learned (0.9) and keeps `kept` once the second trains."""
    return {"seeds": [0], "classes": {
        "dance": _class(list(range(1, 41)), [0.9] * 20 + [kept] * 20, end=20),
        "fly": _class(list(range(21, 41)), [0.9] * 20, end=40),
    }}


def _summary(experiments: dict[str, Any]) -> dict[str, Any]:
    return {"data": "icdl", "seeds": 1, "level": "medium", "demos": None, "trials": 1, "wall_s": 1.0,
            "experiments": experiments}


def _verdicts(tmp_path: Path, experiments: dict[str, Any]) -> list[str]:
    stay = write_paper_comparison(tmp_path / "cmp.md", _summary(experiments))
    text = (tmp_path / "cmp.md").read_text()
    assert all(f"- {line}" in text for line in stay)  # the differences that stay, as returned
    return [line for line in text.splitlines() if line.startswith(("- holds", "- better than the paper", "- differs"))]


def test_table1_verdicts_follow_the_numbers(tmp_path: Path) -> None:
    good = {"axis": "train.batch_size", "values": {"1": _single([0.5] * 10 + [0.99] * 10),
                                                   "5": _single([0.0] * 20)}}
    lines = _verdicts(tmp_path, {"table1": good})
    assert lines[0].startswith("- holds: the paper says batch size 1") and "0.99 vs 0.00" in lines[0]
    assert lines[1].startswith("- differs: the paper says batch 1 reaches robustness 0.78") and "0.50" in lines[1]
    text = (tmp_path / "cmp.md").read_text()
    assert "0.99 ± 0.00 (0.97)" in text  # ours at S20 beside the paper's
    assert "## Differences that stay\n\n- Paper: batch 1 reaches robustness 0.78" in text


def test_fig5_reach_claims(tmp_path: Path) -> None:
    ramp = [min(1.0, k / 12) for k in range(1, 21)]
    assert first_reaching(_single(ramp)["classes"]["dance"]["curve"], "easy", 0.99) == 12
    fig5 = {"axis": "classes", "values": {"dance": _single(ramp)}}
    fly = _single([0.1] * 20)
    fly["classes"] = {"fly": fly["classes"]["dance"]}
    fig5["values"]["fly"] = fly
    lines = _verdicts(tmp_path, {"fig5": fig5})
    assert lines[0].startswith("- holds: the paper says dance needs about 12") and "after 12" in lines[0]
    assert lines[1].startswith("- holds: the paper says fly needs all 20")  # fly never gets there, dance does


def test_fewer_demonstrations_or_more_robustness_than_the_paper_is_better_not_equal(tmp_path: Path) -> None:
    fast = [min(1.0, k / 4) for k in range(1, 21)]  # easy 1.0 from the 4th demonstration: the paper needs about 12
    fig5 = {"axis": "classes", "values": {"dance": _single(fast)}}
    fly = _single([min(1.0, k / 6) for k in range(1, 21)])  # the hardest class still, after 6 instead of 20
    fly["classes"] = {"fly": fly["classes"]["dance"]}
    fig5["values"]["fly"] = fly
    table1 = {"axis": "train.batch_size", "values": {"1": _single([1.0] * 20), "5": _single([0.0] * 20)}}
    lines = _verdicts(tmp_path, {"fig5": fig5, "table1": table1})
    assert lines[1].startswith("- better than the paper: the paper says batch 1 reaches robustness 0.78")
    assert lines[2].startswith("- better than the paper: the paper says dance needs about 12") and "after 4" in lines[2]
    assert lines[3].startswith("- better than the paper: the paper says fly needs all 20") and "after 6" in lines[3]
    text = (tmp_path / "cmp.md").read_text()
    assert "## Where ours is better than the paper\n\n- Paper: batch 1 reaches robustness 0.78" in text
    assert "## Differences that stay\n\n- Every checked claim holds or ours is better." in text
    fig5["values"]["fly"] = _single([min(1.0, k / 2) for k in range(1, 21)])  # fly no longer the hardest: differs
    fig5["values"]["fly"]["classes"] = {"fly": fig5["values"]["fly"]["classes"]["dance"]}
    assert _verdicts(tmp_path, {"fig5": fig5})[1].startswith("- differs: the paper says fly needs all 20")


def test_naive_forgetting_and_replay_claims(tmp_path: Path) -> None:
    forgot, kept = _naive(0.1), _naive(0.85)
    assert robustness_across_next(forgot, "medium") == (0.9, 0.1)
    assert old_class_robustness(kept, "medium") == pytest.approx(0.85)
    fig6 = {"axis": "strategy", "values": {"naive": forgot, "replay-continuous": kept, "replay-after": _naive(0.5)}}
    lines = _verdicts(tmp_path, {"fig6": fig6})
    assert lines[0].startswith("- holds: the paper says the naive model forgets") and "0.90" in lines[0]
    assert lines[1].startswith("- differs: the paper says both generative-replay")  # 0.875 vs 0.70
    assert lines[2].startswith("- holds: the paper says continuous replay does better")
    fig6["values"]["naive"] = _naive(0.9)
    assert _verdicts(tmp_path, {"fig6": fig6})[0].startswith("- differs: the paper says the naive model forgets")
