"""Benchmark of the teaching loop; prints JSON.

Default (quick, well under a minute): a one-class, 6-demonstration run of `teach` with the default per-demonstration
work (100 samples judged, 10 replayed in MuJoCo, a 20 + 10 synthetic judge, a video), its wall time
per demonstration beside the baseline measured in the same process: the bare parts of one
demonstration called directly (demonstrator, learner update, command judging, 10 replays). The
difference is the loop's own cost (failure breakdown, safety summaries, checkpoint, bookkeeping).

``--full``: the main job itself, ``pepper-imitate teach`` with no arguments in a subprocess, stage by stage,
first with an empty demonstration cache (every demonstration rendered and read from its pixels: the baseline)
and then again with the cache it filled; each with and without videos (goals on 2 cores: <= 15 s, and
<= 10 s with ``--no-video``, warm), the reports compared, and ``pepper-imitate --help``'s start-up time.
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
GOALS_S = {"teach": 15.0, "teach --no-video": 10.0, "help": 0.5}
# Stages of the loop that run once per demonstration (the rest: judge and videos, once per run).
PER_DEMO_STAGES = ("demonstrate", "update", "evaluate", "checkpoint")


def quick() -> dict:
    """One class, 6 demonstrations, against the bare parts of one demonstration."""
    import numpy as np
    import torch

    from experiments.run.config import RunConfig
    from experiments.run.judge import Judge, make_accept
    from experiments.run.session import build_learner, start_run
    from pepper_sim.demonstrator import Demonstrator
    from pepper_sim.files.motion_file import read_motions
    from pepper_sim.sim.execute import execute_planar
    from pepper_sim.sim.simulator import PepperSimulator

    torch.set_num_threads(1)
    cfg = RunConfig(classes=("wave",), max_demos=6, consecutive=6)
    # Warm torch up first (its first update and sampling allocate), so that neither side pays for it.
    warm = build_learner(cfg)  # the angles-only learner: its allocations warm up the wider one's too
    warm.observe([np.zeros((30, 4), np.float32)], "wave")
    warm.sample("wave", cfg.n_samples, 0)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        report = start_run(cfg, Path(tmp) / "run", progress=False)
        loop_s = time.perf_counter() - t0
        judge = Judge.from_motions(read_motions(Path(tmp) / "run" / "judge_demos.npz"), "bench", cfg.retarget,
                                   cfg.flag_channels)
    demos = report["summary"]["demos_total"]
    stages = report["timing"]["stages_s"]
    per_demo_loop = sum(stages[k] for k in PER_DEMO_STAGES) / demos

    # Baseline: the same work per demonstration, each part called bare.
    learner = build_learner(cfg, judge.channels)
    learner.accept = make_accept(judge)
    evaluator = judge.evaluator(cfg.n_samples, 0)
    sim = PepperSimulator()
    parts = {"demonstrate": 0.0, "update": 0.0, "evaluate": 0.0}
    demonstrator = Demonstrator(seed=100)
    demonstrator.perform("wave", n=1)  # builds its renderer, as the loop's judge batch did before its stream
    for _ in range(demos):
        t = time.perf_counter()
        demo = demonstrator.perform("wave", n=1)
        parts["demonstrate"] += time.perf_counter() - t
        t = time.perf_counter()
        learner.observe([judge.channels.encode(demo, 0)], "wave")
        parts["update"] += time.perf_counter() - t
        t = time.perf_counter()
        evaluator(learner)
        x, lengths = learner.sample("wave", cfg.n_samples, 0)
        deg = judge.channels.decode(x, lengths)[0]
        for k in range(cfg.n_executed):
            execute_planar(deg[k, : lengths[k]], judge.arm_up["wave"], fps=judge.fps, sim=sim,
                           representation=judge.channels.representation)
        parts["evaluate"] += time.perf_counter() - t
    bare = sum(parts.values()) / demos
    return {
        "quick_run": {"classes": list(cfg.classes), "demos": demos, "wall_s": round(loop_s, 3),
                      "stages_s": stages},
        "per_demo_s": {"loop": round(per_demo_loop, 4), "bare_parts_baseline": round(bare, 4),
                       "loop_over_bare_ratio": round(per_demo_loop / bare, 3),
                       "bare_parts": {k: round(v / demos, 4) for k, v in parts.items()}},
        "judge_and_video_s": {"judge": stages.get("judge"), "videos": stages.get("videos")},
    }


def _teach(tmp: Path, cache: Path, *options: str) -> dict:
    """`pepper-imitate teach --quiet OPTIONS` in a subprocess with the given demonstration cache."""
    out = tmp / f"run{len(list(tmp.glob('run*')))}"
    env = {**os.environ, "PYTHONPATH": str(REPO), "PEPPER_IMITATION_CACHE": str(cache)}
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "experiments.cli", "teach", "--quiet", "--out", str(out), *options],
                          cwd=tmp, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"teach failed ({proc.returncode}): {proc.stderr[-2000:]}")
    report = json.loads((out / "report.json").read_text())
    return {"wall_s": round(wall, 2), "stages_s": report["timing"]["stages_s"], "report": report}


def _same(a: dict, b: dict) -> bool:
    """Whether two reports agree in everything but their timing."""
    return {k: v for k, v in a.items() if k != "timing"} == {k: v for k, v in b.items() if k != "timing"}


def full() -> dict:
    """The main job cold (empty cache: the baseline) and warm, with and without videos, and --help."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp, cache = Path(tmp), Path(tmp) / "cache"
        runs = {"cold": _teach(tmp, cache), "warm": _teach(tmp, cache)}
        runs["cold --no-video"] = _teach(tmp, tmp / "cache2", "--no-video")
        runs["warm --no-video"] = _teach(tmp, cache, "--no-video")
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "experiments.cli", "--help"], env={**os.environ, "PYTHONPATH": str(REPO)},
                   capture_output=True, check=True)
    help_s = time.perf_counter() - t0
    s = runs["warm"]["report"]["summary"]
    return {
        "runs": {name: {"wall_s": r["wall_s"], "stages_s": r["stages_s"]} for name, r in runs.items()},
        "goals_s": GOALS_S,
        "within_goals": {"teach": runs["warm"]["wall_s"] <= GOALS_S["teach"],
                         "teach --no-video": runs["warm --no-video"]["wall_s"] <= GOALS_S["teach --no-video"],
                         "help": help_s <= GOALS_S["help"]},
        "help_s": round(help_s, 3),
        "reports_identical": {"cold vs warm": _same(runs["cold"]["report"], runs["warm"]["report"]),
                              "no-video cold vs warm": _same(runs["cold --no-video"]["report"],
                                                             runs["warm --no-video"]["report"])},
        "all_reached": s["all_reached"], "demos_total": s["demos_total"], "table": s["table"],
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="time the whole main job, cold and warm (minutes)")
    args = parser.parse_args()
    print(json.dumps(full() if args.full else quick(), indent=2))
