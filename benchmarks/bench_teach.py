"""Benchmark of the teaching loop; prints JSON.

Default (quick, well under a minute): a one-class, 6-demonstration run of `teach` with the default per-demonstration
work (100 samples judged, 10 replayed in MuJoCo, a 20 + 10 synthetic judge, a video), its wall time
per demonstration beside the baseline measured in the same process: the bare parts of one
demonstration called directly (demonstrator, learner update, command judging, 10 replays). The
difference is the loop's own cost (failure breakdown, safety summaries, checkpoint, bookkeeping).

``--full``: the main job itself, ``pepper-imitate teach`` with no arguments in a subprocess (goal:
<= 300 s on 2 cores, every class at the target), with its summary.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
GOAL_S = 300.0
# Stages of the loop that run once per demonstration (the rest: judge and videos, once per run).
PER_DEMO_STAGES = ("demonstrate", "update", "judge_commands", "execute", "checkpoint")


def quick() -> dict:
    """One class, 6 demonstrations, against the bare parts of one demonstration."""
    import numpy as np
    import torch

    from experiments.learner_eval import make_accept
    from experiments.teach import build_learner, run_teach
    from experiments.teach_config import TeachConfig
    from experiments.teach_eval import Judge
    from pepper_sim.demonstrator import Demonstrator
    from pepper_sim.execute import execute_planar
    from pepper_sim.motion_file import read_motions
    from pepper_sim.simulator import PepperSimulator
    from vae.data import denormalize, normalize

    torch.set_num_threads(1)
    cfg = TeachConfig(classes=("wave",), max_demos=6, consecutive=6)
    # Warm torch up first (its first update and sampling allocate), so that neither side pays for it.
    warm = build_learner(cfg, None)
    warm.observe([np.zeros((30, 4), np.float32)], "wave")
    warm.sample("wave", cfg.n_samples, 0)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        report = run_teach(cfg, Path(tmp) / "run", progress=False)
        loop_s = time.perf_counter() - t0
        judge = Judge.from_motions(read_motions(Path(tmp) / "run" / "judge_demos.npz"), "bench")
    demos = report["summary"]["demos_total"]
    stages = report["timing"]["stages_s"]
    per_demo_loop = sum(stages[k] for k in PER_DEMO_STAGES) / demos

    # Baseline: the same work per demonstration, each part called bare.
    learner = build_learner(cfg, make_accept(judge.intervals))
    evaluator = judge.evaluator(cfg.n_samples, 0)
    sim = PepperSimulator()
    parts = {"demonstrate": 0.0, "update": 0.0, "judge_commands": 0.0, "execute": 0.0}
    demonstrator = Demonstrator(seed=100)
    demonstrator.perform("wave", n=1)  # builds its renderer, as the loop's judge batch did before its stream
    for _ in range(demos):
        t = time.perf_counter()
        demo = demonstrator.perform("wave", n=1)
        parts["demonstrate"] += time.perf_counter() - t
        t = time.perf_counter()
        learner.observe([normalize(demo.sequence(0))], "wave")
        parts["update"] += time.perf_counter() - t
        t = time.perf_counter()
        evaluator(learner)
        x, lengths = learner.sample("wave", cfg.n_samples, 0)
        parts["judge_commands"] += time.perf_counter() - t
        t = time.perf_counter()
        deg = denormalize(x)
        for k in range(cfg.n_executed):
            execute_planar(deg[k, : lengths[k]], judge.arm_up["wave"], fps=judge.fps, sim=sim)
        parts["execute"] += time.perf_counter() - t
    bare = sum(parts.values()) / demos
    return {
        "quick_run": {"classes": list(cfg.classes), "demos": demos, "wall_s": round(loop_s, 3),
                      "stages_s": stages},
        "per_demo_s": {"loop": round(per_demo_loop, 4), "bare_parts_baseline": round(bare, 4),
                       "loop_over_bare_ratio": round(per_demo_loop / bare, 3),
                       "bare_parts": {k: round(v / demos, 4) for k, v in parts.items()}},
        "judge_and_video_s": {"judge": stages.get("judge"), "videos": stages.get("videos")},
    }


def full() -> dict:
    """`pepper-imitate teach` with no arguments, timed end to end in a subprocess."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "experiments.cli", "teach", "--quiet"], cwd=tmp,
                              env={**os.environ, "PYTHONPATH": str(REPO)}, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"teach failed ({proc.returncode}): {proc.stderr[-2000:]}")
        run = next((Path(tmp) / "runs").iterdir())
        report = json.loads((run / "report.json").read_text())
    s = report["summary"]
    return {
        "main_job": {"wall_s": round(wall, 1), "goal_s": GOAL_S, "within_goal": wall <= GOAL_S,
                     "all_reached": s["all_reached"], "demos_total": s["demos_total"],
                     "stages_s": report["timing"]["stages_s"]},
        "classes": {c: {k: v[k] for k in ("demos", "reached_target", "robustness", "executed_robustness",
                                         "diversity", "class_success", "safety_rate", "forgetting")}
                    for c, v in s["classes"].items()},
        "table": s["table"],
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="time the whole main job (minutes)")
    args = parser.parse_args()
    print(json.dumps(full() if args.full else quick(), indent=2))
