"""Run a benchmark: every unfinished run of the plan on the grid's backends, then the tables and plots.

A run is one teaching session (`experiments.run.session`) of one strategy, seed and class order, without videos or
plots, checkpointed after every step. Its result is stored under ``out/trials/<run_id>/result.json`` the moment it
finishes (the grid's layout, `experiments.grid.table`), its run folder is ``out/trials/<run_id>/run/``; a killed
benchmark resumes: finished runs are read back, a run that was cut off resumes from its last checkpoint.
"""

from __future__ import annotations

import logging
import os
import resource
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from experiments.benchmark.plan import BenchmarkPlan
from experiments.benchmark.table import write_outputs
from experiments.errors import ExperimentError
from experiments.grid.backends import run_local, run_ray
from experiments.grid.options import BACKENDS
from experiments.grid.table import load_finished, write_result

SYNTHETIC = "synthetic demonstrator"  # the `data` a result of a synthetic benchmark names


def run_config(params: dict[str, Any]) -> Any:
    """The teaching run (`experiments.run.config.RunConfig`) of a benchmark trial's parameters."""
    from experiments.run.config import RunConfig

    return RunConfig(classes=tuple(params["classes"]), strategy=params["strategy"], seed=params["seed"],
                     max_demos=params["max_demos"], consecutive=params["consecutive"], n_samples=params["n_samples"],
                     n_executed=params["n_executed"], reference_demos=params["reference_demos"],
                     heldout_demos=params["heldout_demos"], data=params["data"], specs=params.get("specs"),
                     learner=params["learner"], videos=False, plots=False)


def check_plan(plan: BenchmarkPlan) -> None:
    """Refuse, before anything runs, a class the demonstrations lack and settings no teaching run accepts."""
    from experiments.benchmark.plan import data_classes, shipped_classes

    known = data_classes(plan.data) if plan.data else shipped_classes(plan.specs)
    missing = [c for c in plan.classes if c not in known]
    if missing:
        mine = f" and {plan.specs}" if plan.specs else ""
        source = plan.data or f"the shipped class specs (pepper_sim/specs){mine}"
        raise ExperimentError(f"field 'classes': {missing[0]!r} is not a class of {source} (known: {list(known)})")
    run_config(plan.trials()[0].params)


def run_one(payload: dict[str, Any]) -> dict[str, Any]:
    """One benchmark run (a worker process or a Ray trial): teach, or resume a cut-off attempt; its figures."""
    import torch

    from evaluation.continual import continual_figures
    from experiments.run.session import resume_run, start_run
    from experiments.run.state import CONFIG_FILE, LEARNER_DIR, latest_step_dir
    from vae.strategies import Strategy

    torch.set_num_threads(1)
    params = payload["params"]
    run_dir = Path(payload["run_dir"])
    t0 = time.perf_counter()
    if (run_dir / CONFIG_FILE).is_file():
        report = resume_run(run_dir, progress=False)
    else:
        report = start_run(run_config(params), run_dir, progress=False)
    learner = Strategy.load(latest_step_dir(run_dir) / LEARNER_DIR)
    matrix = [[float("nan") if v is None else v for v in row] for row in report["accuracy_matrix"]["robustness"]]
    classes = report["summary"]["classes"]
    per_class = {label: {"demos": s["demos"], "reached_target": s["reached_target"],
                         "final_medium": s["robustness"]["medium"],
                         "executed_medium": None if s["executed_robustness"] is None
                         else s["executed_robustness"]["medium"],
                         "safety_rate": s["safety_rate"]} for label, s in classes.items()}
    return {
        "trial_id": payload["trial_id"],
        "params": params,
        "data": payload["data"],
        "accuracy_matrix": report["accuracy_matrix"]["robustness"],
        **continual_figures(matrix),
        "per_class": per_class,
        "memory_bytes": getattr(learner, "memory_bytes", 0),
        "wall_s": round(time.perf_counter() - t0, 3),
        # the worker's peak resident memory (a pool worker that ran an earlier run carries that run's peak)
        "peak_rss_mib": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "run_dir": payload["run_dir"],
    }


def run_benchmark(plan: BenchmarkPlan, out: str | os.PathLike[str], *, backend: str = "local",
                  workers: int | None = None, address: str | None = None,
                  log: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the plan's unfinished runs under ``out`` on ``backend``; write benchmark.json/.md/.html and the plots.
    Returns the benchmark.json document."""
    if backend not in BACKENDS:
        raise ExperimentError(f"backend {backend!r} is not one of {BACKENDS}")
    if workers is not None and workers < 1:
        raise ExperimentError(f"workers: {workers} must be >= 1")
    check_plan(plan)
    say = log or logging.getLogger(__name__).info
    out = Path(out).resolve()
    data = Path(plan.data).resolve() if plan.data else Path(SYNTHETIC)
    trials = plan.trials()
    results = load_finished(out, trials, data)
    pending = [t for t in trials if t.trial_id not in results]
    say(f"benchmark: {len(trials)} runs, {len(results)} already finished, {len(pending)} to run on {backend}")
    payloads = [{"trial_id": t.trial_id, "params": t.params, "data": str(data),
                 "run_dir": str(out / "trials" / t.trial_id / "run")} for t in pending]

    def on_done(result: dict[str, Any]) -> None:
        write_result(out, result)
        results[result["trial_id"]] = result
        p = result["params"]
        say(f"[{len(results)}/{len(trials)}] {p['strategy']} seed {p['seed']} order {','.join(p['classes'])}: "
            f"average accuracy {result['final_average_accuracy']:.2f}, {result['wall_s']:.1f} s")

    t0 = time.perf_counter()
    if backend == "local":
        failures = run_local(payloads, workers or os.cpu_count() or 1, on_done, work=run_one)
    else:
        failures = run_ray(payloads, workers, on_done, storage=out / "ray", address=address, work=run_one)
    ordered = [results[t.trial_id] for t in trials if t.trial_id in results]
    meta = {"backend": backend, "workers": workers, "ran": len(pending) - len(failures),
            "wall_s": round(time.perf_counter() - t0, 3)}
    doc = write_outputs(out, plan, ordered, meta)
    if failures:
        listed = "; ".join(f"{tid}: {msg}" for tid, msg in failures[:5])
        raise ExperimentError(f"{out}: {len(failures)} of {len(pending)} runs failed ({listed}); rerun to retry them")
    return doc
