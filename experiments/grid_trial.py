"""One grid trial: a train run (`experiments.train_run.run_training`) summarised for the results table.

`run_trial` runs in a worker process (local pool) or a Ray trial; it takes and returns JSON-ready
dicts only, so it crosses process and machine boundaries unchanged. The run's own outputs (report.json,
checkpoint) go to the payload's `run_dir`; per-trial plots are skipped (the grid's tables replace them).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from pepper_sim.atomic_io import sweep_temporaries
from pepper_sim.motion_file import Motions


def run_trial(payload: dict[str, Any]) -> dict[str, Any]:
    """Train with `payload["params"]` on `payload["data"]` into `payload["run_dir"]`; return the trial's result."""
    import torch

    from experiments.grid_metrics import summarize_curve
    from experiments.train_run import load_dataset, run_training
    from vae.config import ModelConfig, StrategyConfig, TrainConfig

    torch.set_num_threads(1)
    sweep_temporaries(payload["run_dir"])  # what a killed earlier attempt of this trial left
    params = payload["params"]
    t0 = time.perf_counter()
    data = first_demos(load_dataset(payload["data"]), params["demos"])
    report = run_training(
        data,
        params["strategy"],
        model_cfg=ModelConfig.from_dict(params["model"]),
        train_cfg=TrainConfig.from_dict(params["train"]),
        strategy_cfg=StrategyConfig.from_dict(params["replay"]),
        classes=params["classes"],
        seed=params["seed"],
        out=payload["run_dir"],
        plots=False,
    )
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


def first_demos(motions: Motions, demos: int | None) -> Motions:
    """Keep the first `demos` training demonstrations of each class (file order) and the whole test split."""
    if demos is None:
        return motions
    keep = np.zeros(len(motions), dtype=bool)
    for label in motions.classes:
        train = np.flatnonzero((motions.labels == label) & (motions.split == "train"))
        keep[train[:demos]] = True
    keep |= motions.split == "test"
    return motions.select(keep)
