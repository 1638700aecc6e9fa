"""Hyperparameter grid search: expand a spec, skip finished trials, run the rest, write the tables.

`run_grid(spec, out)` is what `pepper-imitate grid` calls (`reproduce` calls `run_trials` on the union
of its experiments' trials). Every trial
is one train run (`experiments.grid.trial.run_trial`); its result is stored under
``out/trials/<trial_id>/`` the moment it finishes, so a grid that was interrupted resumes where it
stopped: trials with a stored result are not run again (their ids hash their parameters).
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from experiments.errors import ExperimentError
from experiments.grid.backends import run_local, run_ray
from experiments.grid.options import BACKENDS
from experiments.grid.spec import SECTIONS, GridSpec, Trial
from experiments.grid.table import best_per_strategy, fmt_figure, load_finished, table_rows, write_result, write_tables


@dataclass(frozen=True)
class GridOutcome:
    """What a grid run did: the table rows, the best config per strategy, and how many trials ran now."""

    # One row per finished trial (including those finished by an earlier, interrupted run).
    rows: list[dict[str, Any]]
    # Per strategy: the best config's params, seeds, mean and std of its figures.
    best: dict[str, dict[str, Any]]
    # Trials run by this call (the others were already finished).
    ran: int
    # Trials skipped because their result was already stored.
    skipped: int
    # Every trial's stored result, by trial id.
    results: dict[str, dict[str, Any]]


def run_grid(spec: GridSpec, out: str | os.PathLike[str], **options: Any) -> GridOutcome:
    """Run every unfinished trial of `spec`, then write results.csv / results.json under `out`.

    `options` are those of `run_trials` (backend, workers, address, log).
    """
    return run_trials(spec.trials(), out, data=spec.data, level=spec.level, source=spec.source, **options)


def run_trials(
    trials: list[Trial],
    out: str | os.PathLike[str],
    *,
    data: Path,
    level: str,
    source: str,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    log: Callable[[str], None] | None = None,
) -> GridOutcome:
    """Run those `trials` without a stored result under `out` on `backend`; write the tables of all of them.

    `workers` is the pool size (local; default: the CPU count) or the cap on concurrent trials (ray).
    """
    if backend not in BACKENDS:
        raise ExperimentError(f"backend {backend!r} is not one of {BACKENDS}")
    if workers is not None and workers < 1:
        raise ExperimentError(f"workers: {workers} must be >= 1")
    say = log or logging.getLogger(__name__).info
    out = Path(out).resolve()
    results = load_finished(out, trials, data)
    pending = [t for t in trials if t.trial_id not in results]
    say(f"grid {source}: {len(trials)} trials, {len(results)} already finished, {len(pending)} to run on {backend}")
    payloads = [trial_payload(t, data, level, out) for t in pending]

    def on_done(result: dict[str, Any]) -> None:
        write_result(out, result)
        results[result["trial_id"]] = result
        table = result["summary"]["table"]
        say(f"[{len(results)}/{len(trials)}] {result['trial_id']} {describe(result['params'])}: "
            f"final {level} robustness {fmt_figure(table[f'final_robustness_{level}'])}, {result['time_s']:.1f} s")

    t0 = time.perf_counter()
    if backend == "local":
        workers = workers or os.cpu_count() or 1
        failures = run_local(payloads, workers, on_done)
    else:
        failures = run_ray(payloads, workers, on_done, storage=out / "ray", address=address)
    wall = time.perf_counter() - t0
    rows = table_rows(trials, results)
    best = best_per_strategy(rows, level)
    meta = {"spec": source, "data": str(data), "level": level, "backend": backend, "workers": workers,
            "trials": len(trials), "ran": len(pending) - len(failures), "wall_s": round(wall, 3)}
    write_tables(out, rows, best, meta)
    if failures:
        listed = "; ".join(f"{tid}: {msg}" for tid, msg in failures[:5])
        raise ExperimentError(f"{out}: {len(failures)} of {len(pending)} trials failed ({listed}); rerun to retry them")
    return GridOutcome(rows=rows, best=best, ran=len(pending), skipped=len(trials) - len(pending), results=results)


def trial_payload(trial: Trial, data: Path, level: str, out: Path) -> dict[str, Any]:
    """The JSON-ready job description of one trial (what a worker process or Ray trial receives)."""
    return {
        "trial_id": trial.trial_id,
        "params": trial.params,
        "data": str(data),
        "level": level,
        "run_dir": str(out / "trials" / trial.trial_id / "run"),
    }


def describe(params: dict[str, Any]) -> str:
    """A short human line for a trial's parameters (non-default fields only)."""
    parts = [params["strategy"], "+".join(params["classes"]), f"seed={params['seed']}"]
    if params.get("demos") is not None:
        parts.append(f"demos={params['demos']}")
    for section in SECTIONS:
        parts += [f"{k}={v}" for k, v in params[section].items()]
    return " ".join(parts)
