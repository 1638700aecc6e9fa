"""Benchmark of one teaching step's cost against the number of classes learned; prints JSON.

A step is what the loop does after a demonstration (`experiments.run.session`): the learner update (10 updates of
replay-continuous, each with replayed samples of at most ``StrategyConfig.replay_classes`` earlier classes, in
rotation, drawn from the snapshot and passed through the judge's filter) and the judgement of every learned class
(100 samples each scored as commands; 10 of the taught class and of one finished class in turn replayed in MuJoCo
and their held-out demos reconstructed, `experiments.run.judge.executed_turn`). It is measured at 3, 6 and 12
learned classes; the 3-class cost, measured in the same run, is the baseline (goal: the 12-class step <= 2x it).
``class_end_s`` is what the curriculum's last step adds once: every other class executed and reconstructed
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


class StepCost:
    """One class count's setting: n - 1 classes taught (2 demonstrations each, untimed), the n-th being taught."""

    def __init__(self, n: int) -> None:
        from experiments.run.judge import Judge, make_accept
        from experiments.run.state import MotorRange
        from pepper_sim.sim.simulator import PepperSimulator
        from vae.data import normalize
        from vae.strategies import make_strategy

        self.n = n
        motions = curriculum(n)
        self.judge = Judge.from_motions(motions, "bench")
        train = motions.where(split="train")
        self.learner = make_strategy("replay-continuous", seed=0)
        self.learner.accept = make_accept(self.judge, self.learner.strategy_cfg.accept_level)
        self.evaluator = self.judge.evaluator(100, 0)
        self.sim, self.motors = PepperSimulator(), MotorRange()
        self.classes = train.classes
        for label in self.classes[:-1]:
            demos = train.where(label=label)
            for i in range(2):
                self.learner.observe([normalize(demos.sequence(i))], label)
            self.learner.end_class(label)
        self.last = train.where(label=self.classes[-1])
        self.times: dict[str, list[float]] = {"update": [], "replay": [], "judge": [], "execute": []}
        self.row: dict = {}

    def step(self, i: int) -> None:
        """Time step ``i`` of the n-th class: the update, its replay share, the judgement, its MuJoCo share."""
        from experiments.run.judge import executed_figures, executed_turn, judge_step
        from vae.data import normalize

        learner, judge, sim, motors = self.learner, self.judge, self.sim, self.motors
        t0 = time.perf_counter()
        learner.observe([normalize(self.last.sequence(i))], self.classes[-1])
        t1 = time.perf_counter()
        executed = executed_turn(self.classes[-1], self.classes[:-1], i)
        self.row = judge_step(judge, self.evaluator, learner, 10, "3d", sim, motors, executed)
        t2 = time.perf_counter()
        turn = learner.replay_turn  # the replay share of the update: its 10 batches' replay, the rotation restored
        with learner.learners[0].trainer.rng.active():
            for _ in range(learner.train_cfg.repetitions):
                learner.replayed(1)
        learner.replay_turn = turn
        t3 = time.perf_counter()
        drawn = self.evaluator.samples(learner, executed)
        t4 = time.perf_counter()
        executed_figures(judge, drawn, 10, "3d", sim, motors)
        t5 = time.perf_counter()
        for key, value in (("update", t1 - t0), ("judge", t2 - t1), ("replay", t3 - t2), ("execute", t5 - t4)):
            self.times[key].append(value)
        self.row.update(step=1, measured_at={label: int(label in executed) for label in self.row["robustness"]})

    def result(self) -> dict:
        """The medians, and the one-off cost of the class's end after the last step timed."""
        from experiments.run.judge import measure_rest

        t0 = time.perf_counter()
        measure_rest(self.judge, self.evaluator, self.learner, self.row, 10, "3d", self.sim, self.motors)
        class_end = time.perf_counter() - t0
        median = {k: statistics.median(v) for k, v in self.times.items()}
        return {"classes": self.n, "update_s": round(median["update"], 4),
                "of_which_replay_s": round(median["replay"], 4), "judge_s": round(median["judge"], 4),
                "of_which_execute_s": round(median["execute"], 4),
                "step_s": round(median["update"] + median["judge"], 4), "class_end_s": round(class_end, 4)}


def main() -> None:
    import torch

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=3, help="steps timed per class count, interleaved (median "
                        "reported)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    settings = [StepCost(n) for n in COUNTS]
    for i in range(args.steps):  # interleaved, so that a change of the machine's load reaches every count alike
        for setting in settings:
            setting.step(i)
    rows = [setting.result() for setting in settings]
    base = rows[0]["step_s"]
    for row in rows:
        row["over_3_classes"] = round(row["step_s"] / base, 3)
    print(json.dumps({"baseline": "the 3-class step of this run", "steps_timed": args.steps, "rows": rows,
                      "goal_12_over_3": 2.0, "meets_goal": rows[-1]["over_3_classes"] <= 2.0}, indent=2))


if __name__ == "__main__":
    main()
