"""Where grid trials run: `local` (a process pool over the cores) or `ray` (Ray Tune, local or a cluster).

Both take JSON-ready trial payloads, run `experiments.grid.trial.run_trial` (or another module-level ``work``
function of a payload, e.g. a benchmark run) on each with one torch thread per worker, and hand every finished
result to `on_done` in the driver as soon as it arrives (so an interrupted grid keeps what finished).
They return the failures as (trial_id, message) pairs.
"""

from __future__ import annotations

import json
import multiprocessing
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from experiments.errors import ExperimentError
from experiments.grid.trial import run_trial

# A Ray trial whose worker or node dies is restarted this many times (from scratch: a trial is deterministic).
RAY_TRIAL_RETRIES = 3
OnDone = Callable[[dict[str, Any]], None]
Work = Callable[[dict[str, Any]], dict[str, Any]]  # payload -> JSON-ready result holding its "trial_id"


PARENT_POLL_S = 1.0  # how often a local worker checks that the driver that spawned it is still alive


def exit_with_parent(parent: int) -> None:
    """Pool-worker initializer: a daemon thread ends the worker once its driver ``parent`` is gone (a driver killed
    by a signal runs no clean-up, and its spawned workers would otherwise compute their trials on; every trial
    checkpoints atomically, so the rerun resumes them)."""
    import threading
    import time

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="exit-with-parent").start()


def run_local(payloads: list[dict[str, Any]], workers: int, on_done: OnDone,
              work: Work = run_trial) -> list[tuple[str, str]]:
    """Run `work` on the payloads on a pool of `workers` spawned processes (each ends with the driver,
    `exit_with_parent`); results reach `on_done` as they finish."""
    failures: list[tuple[str, str]] = []
    if not payloads:
        return failures
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=min(workers, len(payloads)), mp_context=ctx,
                               initializer=exit_with_parent, initargs=(os.getpid(),))
    try:
        futures = {pool.submit(work, p): p["trial_id"] for p in payloads}
        for future in as_completed(futures):
            try:
                result = future.result()
            except Exception as exc:  # a failed trial must not lose the others: reported after the grid
                failures.append((futures[future], f"{type(exc).__name__}: {exc}"))
                continue
            on_done(result)
    finally:  # on an interrupt, queued trials are dropped rather than run to the end
        pool.shutdown(wait=True, cancel_futures=True)
    return failures


def _ray_trainable(config: dict[str, Any], work: Work = run_trial) -> None:
    """Ray Tune function trainable: one trial, its result reported as JSON (it crosses machines)."""
    from ray import tune

    tune.report({"result_json": json.dumps(work(config["trial"]))})


def run_ray(
    payloads: list[dict[str, Any]],
    workers: int | None,
    on_done: OnDone,
    *,
    storage: Path,
    address: str | None = None,
    work: Work = run_trial,
) -> list[tuple[str, str]]:
    """Run the payloads as one Ray Tune grid (`tune.Tuner`, a grid_search over the payloads).

    `address` joins a running cluster (`ray.init(address=...)`); without it a local instance is started
    with `workers` CPUs (and shut down after). `workers` also caps the concurrent trials.
    """
    try:
        import ray
        from ray import tune
    except ImportError as exc:
        raise ExperimentError(f"backend 'ray' needs Ray Tune: pip install '.[distributed]' ({exc})") from None
    failures: list[tuple[str, str]] = []
    if not payloads:
        return failures

    class _Collect(tune.Callback):
        """Hands each trial's reported result to `on_done` in the driver as it arrives."""

        def on_trial_result(self, iteration: int, trials: list, trial: Any, result: dict, **info: Any) -> None:
            on_done(json.loads(result["result_json"]))

    started = not ray.is_initialized()
    if started:
        if address is not None:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=workers or os.cpu_count(), include_dashboard=False, log_to_driver=False)
    try:
        tuner = tune.Tuner(
            tune.with_resources(tune.with_parameters(_ray_trainable, work=work), {"cpu": 1}),
            param_space={"trial": tune.grid_search(payloads)},
            tune_config=tune.TuneConfig(max_concurrent_trials=workers),
            run_config=tune.RunConfig(storage_path=str(storage.resolve()), name="grid", verbose=0,
                                      callbacks=[_Collect()],
                                      failure_config=tune.FailureConfig(max_failures=RAY_TRIAL_RETRIES)),
        )
        for res in tuner.fit():
            if res.error is not None:
                failures.append((res.config["trial"]["trial_id"], f"{type(res.error).__name__}: {res.error}"))
    finally:
        if started:
            ray.shutdown()
    return failures
