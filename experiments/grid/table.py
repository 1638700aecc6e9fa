"""The grid's results on disk: one `result.json` per finished trial (what resume reads) and the tables.

Layout under the grid's output folder::

    trials/<trial_id>/result.json   # params, summary, curve, time: written atomically when the trial ends
    trials/<trial_id>/run/          # the train run's own outputs (report.json, checkpoint, plots)
    results.csv, results.json       # one row per trial; results.json also names the best config per strategy
"""

from __future__ import annotations

import csv
import io
import json
import math
import statistics
from pathlib import Path
from typing import Any

from evaluation.intervals import LEVELS
from experiments.errors import ExperimentError
from experiments.grid.spec import SECTIONS, TOP_KEYS, Trial
from experiments.grid.trial import SAMPLE_FIGURES
from experiments.run.outputs import MILESTONES
from pepper_sim.files.atomic_io import write_json, write_text


def result_path(out: Path, trial_id: str) -> Path:
    """Where the result of trial `trial_id` lives under the grid folder `out`."""
    return out / "trials" / trial_id / "result.json"


def load_finished(out: Path, trials: list[Trial], data: Path) -> dict[str, dict[str, Any]]:
    """The stored results of those `trials` that already finished on `data` (resume skips them)."""
    done = {}
    for trial in trials:
        path = result_path(out, trial.trial_id)
        if not path.is_file():
            continue
        try:
            result = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ExperimentError(f"{path}: not valid JSON ({exc}); delete it to rerun the trial") from None
        if not isinstance(result, dict) or result.get("params") != trial.params:
            raise ExperimentError(f"{path}: field 'params' does not match trial {trial.trial_id}; "
                                  "delete it to rerun the trial")
        if result.get("data") != str(data):
            raise ExperimentError(f"{path}: field 'data': {result.get('data')!r} is another dataset than "
                                  f"{str(data)!r}; use another output folder")
        done[trial.trial_id] = result
    return done


def write_result(out: Path, result: dict[str, Any]) -> Path:
    """Store one finished trial's result atomically."""
    return write_json(result_path(out, result["trial_id"]), result)


def table_rows(trials: list[Trial], results: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """One flat row per finished trial: its parameters (dotted keys), summary figures and time."""
    rows = []
    for trial in trials:
        result = results.get(trial.trial_id)
        if result is None:
            continue
        p = trial.params
        row: dict[str, Any] = {
            "trial_id": trial.trial_id,
            "config": trial.config_key,
            "strategy": p["strategy"],
            "classes": ",".join(p["classes"]),
            "demos": p["demos"],
            "seed": p["seed"],
        }
        for section in SECTIONS:
            row.update({f"{section}.{k}": v for k, v in p[section].items()})
        row.update(result["summary"]["table"])
        row["time_s"] = result["time_s"]
        rows.append(row)
    return _fill_defaults(rows)


def _fill_defaults(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Give every row every parameter column any row has: a trial's params omit the learner's defaults."""
    columns = list(dict.fromkeys(k for row in rows for k in row if k.split(".")[0] in SECTIONS))
    defaults = {f"{s}.{k}": v for s, cls in SECTIONS.items() for k, v in cls().to_dict().items()}
    filled = []
    for row in rows:
        head = {k: v for k, v in row.items() if k not in columns and not _is_figure(k)}
        params = {k: row.get(k, defaults[k]) for k in sorted(columns)}
        filled.append({**head, **params, **{k: v for k, v in row.items() if _is_figure(k)}})
    return filled


def best_per_strategy(rows: list[dict[str, Any]], level: str) -> dict[str, dict[str, Any]]:
    """Per strategy, the config with the highest mean final `level` robustness over its seeds.

    Ties go to the higher mean final class success, then to the lower mean final test loss.
    """
    groups: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(row["config"], []).append(row)
    best: dict[str, dict[str, Any]] = {}
    for config, members in groups.items():
        entry = {
            "config": config,
            "params": {k: v for k, v in members[0].items() if _is_param(k)},
            "seeds": sorted(r["seed"] for r in members),
            "mean": {k: _mean_of(members, k) for k in FIGURE_KEYS},
            "std": {k: _std_of(members, k) for k in FIGURE_KEYS},
        }
        key = _rank_key(entry, level)
        strategy = members[0]["strategy"]
        if strategy not in best or key > _rank_key(best[strategy], level):
            best[strategy] = entry
    return dict(sorted(best.items()))


def write_tables(out: Path, rows: list[dict[str, Any]], best: dict[str, Any], meta: dict[str, Any]) -> None:
    """Write results.csv (one row per trial) and results.json (meta, rows, best per strategy), atomically."""
    columns = list(dict.fromkeys(k for row in rows for k in row))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _csv_cell(row.get(k)) for k in columns})
    write_text(out / "results.csv", buf.getvalue())
    write_json(out / "results.json", {**meta, "rows": rows, "best": best})


def format_best(best: dict[str, Any], level: str) -> str:
    """A few readable lines naming the best config of each strategy."""
    lines = []
    for strategy, entry in best.items():
        params = ", ".join(f"{k}={v}" for k, v in entry["params"].items()
                           if k not in ("strategy",) and v is not None)
        rob = entry["mean"][f"final_robustness_{level}"]
        lines.append(f"best {strategy}: {params} -> final {level} robustness "
                     f"{fmt_figure(rob)} +- {fmt_figure(entry['std'][f'final_robustness_{level}'])} "
                     f"over seeds {entry['seeds']}")
    return "\n".join(lines)


# The figure columns of the tables, in order (every other column is a parameter).
FIGURE_KEYS = (*(f"{name}_S{k}" for name in ("robustness", "class_success", "diversity") for k in MILESTONES),
               *(f"final_robustness_{lv}" for lv in LEVELS), "final_class_success",
               *(f"final_{name}" for name in SAMPLE_FIGURES), "final_test_loss", "forgetting", "time_s")


def _is_figure(key: str) -> bool:
    return key in FIGURE_KEYS


def _is_param(key: str) -> bool:
    return key in TOP_KEYS or key.split(".")[0] in SECTIONS


def _rank_key(entry: dict[str, Any], level: str) -> tuple[float, float, float]:
    m = entry["mean"]

    def val(name: str, sign: float) -> float:
        v = m.get(name)
        return -math.inf if v is None else sign * v

    return val(f"final_robustness_{level}", 1.0), val("final_class_success", 1.0), val("final_test_loss", -1.0)


def _values(rows: list[dict[str, Any]], key: str) -> list[float]:
    return [float(r[key]) for r in rows if r.get(key) is not None]


def _mean_of(rows: list[dict[str, Any]], key: str) -> float | None:
    vals = _values(rows, key)
    return statistics.fmean(vals) if vals else None


def _std_of(rows: list[dict[str, Any]], key: str) -> float | None:
    vals = _values(rows, key)
    return statistics.pstdev(vals) if vals else None


def _csv_cell(value: Any) -> Any:
    if isinstance(value, float):
        return f"{value:.6g}"
    return "" if value is None else value


def fmt_figure(value: float | None) -> str:
    """A figure of the tables and log lines: 3 decimals, or n/a."""
    return "n/a" if value is None else f"{value:.3f}"
