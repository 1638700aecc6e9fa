"""One grid trial: a train run in the session loop (`experiments.run.session`), summarised for the results table.

`run_trial` runs in a worker process (local pool) or a Ray trial; it takes and returns JSON-ready
dicts only, so it crosses process and machine boundaries unchanged. The run's own outputs (report.json,
checkpoints) go to the payload's `run_dir`, and a killed attempt is resumed there; per-trial plots are
skipped (the grid's tables replace them).

The summary holds per class the figures at each S_k (`experiments.run.outputs.row_at`) and at the end,
and the class means the results table shows.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

from evaluation.forgetting import forgetting
from evaluation.intervals import LEVELS
from experiments.errors import ExperimentError
from experiments.run.outputs import MILESTONES, row_at

SAMPLE_FIGURES = ("diversity", "coverage", "top_share", "novelty")  # how the samples spread (evaluation.coverage)


def run_trial(payload: dict[str, Any]) -> dict[str, Any]:
    """Train with `payload["params"]` on `payload["data"]` into `payload["run_dir"]`; return the trial's result."""
    import torch

    from experiments.config_io import SECTIONS
    from experiments.run.config import TRAIN_DEFAULTS, RunConfig
    from experiments.run.session import resume_run, start_run
    from experiments.run.state import CONFIG_FILE

    torch.set_num_threads(1)  # one intra-op thread per trial: N workers use N cores without oversubscription
    params = payload["params"]
    t0 = time.perf_counter()
    run_dir = Path(payload["run_dir"])
    if (run_dir / CONFIG_FILE).is_file():  # what a killed earlier attempt of this trial left
        report = resume_run(run_dir, progress=False)
    else:
        cfg = RunConfig(**TRAIN_DEFAULTS, data=str(payload["data"]), demos=params["demos"],
                        classes=tuple(params["classes"]), strategy=params["strategy"], seed=params["seed"],
                        learner={s: params[s] for s in SECTIONS if params[s]}, plots=False)
        report = start_run(cfg, run_dir, progress=False)
    curve = report["curve"]
    return {
        "trial_id": payload["trial_id"],
        "params": params,
        "data": payload["data"],
        "summary": summarize_curve(curve, params["classes"], payload["level"]),
        "curve": curve,
        "time_s": round(time.perf_counter() - t0, 3),
        "run_dir": payload["run_dir"],
    }


def class_figures(curve: list[dict[str, Any]], label: str) -> dict[str, Any]:
    """Per-class figures: robustness (3 levels), class success, diversity, coverage, top share, novelty, test loss at
    each S_k and at the end."""
    out: dict[str, Any] = {}
    for k in MILESTONES:
        row = row_at(curve, label, k)
        out[f"S{k}"] = None if row is None else _figures(row, label)
    out["final"] = _figures(curve[-1], label) if label in curve[-1]["robustness"] else None
    return out


def summarize_curve(curve: list[dict[str, Any]], classes: list[str], level: str) -> dict[str, Any]:
    """A trial's summary: per-class figures, and the class means the results table shows (`level` robustness)."""
    if not curve:
        raise ExperimentError("learning curve is empty: the run presented no demonstration")
    if level not in LEVELS:
        raise ExperimentError(f"level {level!r} is not one of {sorted(LEVELS)}")
    per_class = {c: class_figures(curve, c) for c in classes}
    table: dict[str, float | None] = {}
    for name, lv in (("robustness", level), ("class_success", None), ("diversity", None)):
        for k in MILESTONES:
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
