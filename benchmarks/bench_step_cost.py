"""Benchmark of one teaching step's cost against the number of classes learned; prints JSON.

A step is what the loop does after a demonstration (`experiments.run.session`): the learner update (10 updates of
replay-continuous, each with replayed samples of at most ``StrategyConfig.replay_classes`` earlier classes, in
rotation, drawn from the snapshot and passed through the judge's filter) and the judgement of every learned class
(100 samples each scored as commands; 10 of the taught class and of one finished class in turn replayed in MuJoCo
and their held-out demos reconstructed, `experiments.run.judge.executed_turn`). It is measured at 3, 6 and 12
learned classes; the 3-class cost, measured in the same run, is the baseline (goal: the 12-class step <= 2x it).
``class_end_s`` is what a class's last step adds once: every other class executed and reconstructed
(`experiments.run.judge.measure_rest`). The classes are the ICDL 2022 data's three, copied with the angles shifted
by 4 degrees per copy, so that 12 distinct classes exist without rendering (the cost does not depend on what a
class looks like).

    PYTHONPATH=$PWD python benchmarks/bench_step_cost.py [--steps 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

COUNTS = (3, 6, 12)
SHIFT_DEG = 4.0  # angle offset between copies of a class


def curriculum(n: int):
    """Motions of ``n`` classes (copies of the ICDL classes, shifted) with their train / test split."""
    import numpy as np

    from experiments.run.sources import load_dataset
    from pepper_sim.files.motion_file import Motions
    from pepper_sim.files.shared_data import icdl2022_dir

    base = load_dataset(icdl2022_dir())
    seqs, labels, arm_up, split = [], [], [], []
    for k in range(n):
        label = base.classes[k % len(base.classes)]
        copy = k // len(base.classes)
        part = base.where(label=label)
        for i in range(len(part.lengths)):
            t = int(part.lengths[i])
            seqs.append(part.angles_deg[i, :t] + np.float32(copy * SHIFT_DEG))
            arm_up.append(part.arm_up[i, :t])
            labels.append(label if copy == 0 else f"{label}{copy}")
            split.append(str(part.split[i]))
    return Motions.from_sequences(seqs, labels, fps=base.fps, arm_up=arm_up, split=split)


def step_cost(n: int, steps: int) -> dict:
    """Teach n - 1 classes (2 demonstrations each, untimed), then time ``steps`` steps of the n-th class."""
    from experiments.run.judge import Judge, executed_figures, executed_turn, judge_step, make_accept, measure_rest
    from experiments.run.state import MotorRange
    from pepper_sim.sim.simulator import PepperSimulator
    from vae.data import normalize
    from vae.strategies import make_strategy

    motions = curriculum(n)
    judge = Judge.from_motions(motions, "bench")
    train = motions.where(split="train")
    learner = make_strategy("replay-continuous", seed=0)
    learner.accept = make_accept(judge, learner.strategy_cfg.accept_level)
    evaluator = judge.evaluator(100, 0)
    sim, motors = PepperSimulator(), MotorRange()
    classes = train.classes
    for label in classes[:-1]:
        demos = train.where(label=label)
        for i in range(2):
            learner.observe([normalize(demos.sequence(i))], label)
        learner.end_class(label)
    last = train.where(label=classes[-1])
    times: dict[str, list[float]] = {"update": [], "replay": [], "judge": [], "execute": []}
    for i in range(steps):
        t0 = time.perf_counter()
        learner.observe([normalize(last.sequence(i))], classes[-1])
        t1 = time.perf_counter()
        executed = executed_turn(classes[-1], classes[:-1], i)
        row = judge_step(judge, evaluator, learner, 10, "3d", sim, motors, executed)
        t2 = time.perf_counter()
        turn = learner.replay_turn  # the replay share of the update: its 10 batches' replay, the rotation restored
        with learner.learners[0].trainer.rng.active():
            for _ in range(learner.train_cfg.repetitions):
                learner.replayed(1)
        learner.replay_turn = turn
        t3 = time.perf_counter()
        drawn = evaluator.samples(learner, executed)
        t4 = time.perf_counter()
        executed_figures(judge, drawn, 10, "3d", sim, motors)
        t5 = time.perf_counter()
        times["update"].append(t1 - t0)
        times["judge"].append(t2 - t1)
        times["replay"].append(t3 - t2)
        times["execute"].append(t5 - t4)
    row.update(step=1, measured_at={label: int(label in executed) for label in row["robustness"]})
    t6 = time.perf_counter()
    measure_rest(judge, evaluator, learner, row, 10, "3d", sim, motors)
    class_end = time.perf_counter() - t6
    median = {k: statistics.median(v) for k, v in times.items()}
    return {"classes": n, "update_s": round(median["update"], 4), "of_which_replay_s": round(median["replay"], 4),
            "judge_s": round(median["judge"], 4), "of_which_execute_s": round(median["execute"], 4),
            "step_s": round(median["update"] + median["judge"], 4), "class_end_s": round(class_end, 4)}


def main() -> None:
    import torch

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=3, help="steps timed per class count (median reported)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    rows = [step_cost(n, args.steps) for n in COUNTS]
    base = rows[0]["step_s"]
    for row in rows:
        row["over_3_classes"] = round(row["step_s"] / base, 3)
    print(json.dumps({"baseline": "the 3-class step of this run", "steps_timed": args.steps, "rows": rows,
                      "goal_12_over_3": 2.0, "meets_goal": rows[-1]["over_3_classes"] <= 2.0}, indent=2))


if __name__ == "__main__":
    main()
