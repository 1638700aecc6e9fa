"""Learner speed on the ICDL 2022 data (JSON on stdout).

- ``update_ms``: one batch-1 update at the defaults (class-specific), vs the paper's published config
  (ff 2048, K = 10, l1, lr 1e-4) timed in the same run as the baseline;
- ``sample_judge_ms``: 100 prior samples for each of 3 classes generated and judged at 3 levels;
- ``run_s``: a whole class-specific 3-class train run (60 demos) in the session loop, with evaluation after every
  demonstration and a checkpoint when each class ends (as ``pepper-imitate train`` does).
Targets: <= 3 ms (budget 4 ms), <= 30 ms, <= 10 s. Times are the best of a few repeats (robust to a busy machine).
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from evaluation.intervals import Intervals
from experiments.run.config import RunConfig
from experiments.run.judge import LearnerEvaluator, sequences_of
from experiments.run.session import start_run
from pepper_sim.files.importers import load_icdl2022
from pepper_sim.files.shared_data import icdl2022_dir
from vae.config import ModelConfig, TrainConfig
from vae.data import denormalize
from vae.strategies import make_strategy

PAPER_MODEL = ModelConfig(ff_size=2048, class_statistics=False, centered_output=False, norm_first=False,
                          time_encoding="absolute", phase_frames=0.0, decoder_self_attention=True)
PAPER_TRAIN = TrainConfig(lr=1e-4, k_samples=10, recon="l1", repetitions=5, betas=(0.9, 0.999), output_lr_scale=1.0,
                          lr_decay_demos=0.0, feature_weight=0.0, standardized_loss=False)


def update_ms(model_cfg: ModelConfig | None, train_cfg: TrainConfig | None, seqs: list[np.ndarray],
              repeats: int = 3) -> float:
    """Best-of-``repeats`` mean time of one update while presenting ``seqs`` one at a time."""
    best = float("inf")
    for r in range(repeats):
        s = make_strategy("class-specific", model_cfg, train_cfg, seed=r)
        s.observe(seqs[:1], "dance")  # warm-up (allocations, first class)
        t0 = time.perf_counter()
        for q in seqs:
            s.observe([q], "dance")
        best = min(best, (time.perf_counter() - t0) / (len(seqs) * s.train_cfg.repetitions))
    return best * 1e3


def sample_judge_ms(model_cfg: ModelConfig | None, train_cfg: TrainConfig | None, train, repeats: int = 5) -> float:
    """Best time to draw 100 samples of each of 3 classes and judge them at the 3 levels."""
    intervals = Intervals.fit(train.angles_deg, train.lengths, train.labels)
    judge = LearnerEvaluator(intervals, train, None, n_samples=100)
    s = make_strategy("class-specific", model_cfg, train_cfg, seed=0)
    for label in train.classes:
        s.observe(sequences_of(train.where(label=label))[:2], label)
    best = float("inf")
    for r in range(repeats):
        t0 = time.perf_counter()
        for label in s.classes:
            x, lengths = s.sample(label, 100, seed=r)
            judge.judge(label, denormalize(x), lengths)
        best = min(best, time.perf_counter() - t0)
    return best * 1e3


def main() -> int:
    """Measure and print the JSON report; exit 1 without the shared data."""
    torch.set_num_threads(1)
    root = icdl2022_dir()
    if root is None:
        print(json.dumps({"error": "ICDL 2022 dataset not found (../shared or PEPPER_IMITATION_SHARED)"}))
        return 1
    data = load_icdl2022(root)
    train = data.where(split="train")
    seqs = sequences_of(train.where(label="dance"))
    ours, paper = update_ms(None, None, seqs), update_ms(PAPER_MODEL, PAPER_TRAIN, seqs[:6], repeats=1)
    judge_ours, judge_paper = sample_judge_ms(None, None, train), sample_judge_ms(PAPER_MODEL, PAPER_TRAIN, train, 2)
    cfg = RunConfig(protocol="train", data=str(root), classes=tuple(data.classes), strategy="class-specific",
                    n_executed=0, videos=False, plots=False, checkpoints="class")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        report = start_run(cfg, Path(tmp) / "run", progress=False)
        run_s = time.perf_counter() - t0
    stages = report["timing"]["stages_s"]
    result = {
        "update_ms": round(ours, 3), "update_ms_paper_config": round(paper, 3),
        "update_speedup": round(paper / ours, 2), "update_target_ms": 3.0, "update_ok": ours <= 3.0,
        "sample_judge_ms": round(judge_ours, 2), "sample_judge_ms_paper_config": round(judge_paper, 2),
        "sample_judge_target_ms": 30.0, "sample_judge_ok": judge_ours <= 30.0,
        "run_s": round(run_s, 2), "run_train_s": round(stages["update"], 2),
        "run_eval_s": round(stages["evaluate"], 2), "run_checkpoint_s": round(stages["checkpoint"], 2),
        "run_target_s": 10.0, "run_ok": run_s <= 10.0,
        "threads": torch.get_num_threads(),
    }
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
