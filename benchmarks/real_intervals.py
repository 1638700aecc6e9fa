"""Do teaching runs' final samples pass the REAL data's training intervals, as commands and executed? Prints JSON.

For each run folder: the final learner's seeded samples (``--samples``, seed ``--seed``, the run's temperature:
what `pepper-imitate evaluate RUN --data DATA` draws) are scored against the intervals of the data's training
split (no noise floor: the paper's intervals) as commands, and the first ``--executed`` of each class are replayed
in MuJoCo through the run's own execute path (`experiments.run.judge.execute`: its retargeting, safety layer and
judge's arm-up flags) and their measured angles scored against the same intervals. Beside them the run's demos per
class (report.json summary) and the pass rate of the run's own synthetic training demonstrations.

Run: ``python benchmarks/real_intervals.py RUN [RUN ...] --data ../shared/datasets/icdl2022`` (10-20 s a run).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from evaluation.intervals import DEFAULT_LEVEL, Intervals
from experiments.run.judge import Judge, execute, verdicts_of
from experiments.run.sources import JUDGE_FILE, load_dataset
from experiments.run.state import MotorRange, learner_dir, read_run_config
from pepper_sim.files.motion_file import read_motions
from pepper_sim.sim.simulator import PepperSimulator
from vae.strategies import Strategy


def score_run(run: Path, real: Intervals, samples: int, seed: int, executed: int, sim: PepperSimulator) -> dict:
    """Per class of the run: demos, commands and executed medium against ``real``, the judge's demos against it."""
    cfg = read_run_config(run)
    judge = Judge.from_motions(read_motions(run / JUDGE_FILE), str(run), cfg.retarget, cfg.flag_channels)
    learner = Strategy.load(learner_dir(run))
    drawn = judge.evaluator(samples, seed, cfg.temperature).samples(learner)
    against_real = replace(judge, intervals=real, shares=None)  # the angles alone: the real data has no such flags
    run_exec = execute(against_real, drawn, executed, cfg.retarget, sim, MotorRange())
    demos = {c: s["demos"] for c, s in json.loads((run / "report.json").read_text())["summary"]["classes"].items()}
    out = {}
    for label, (deg, lengths, _) in drawn.items():
        commands = verdicts_of(real, None, judge.channels, label, deg, lengths, None, {DEFAULT_LEVEL: 0})
        ref = judge.reference.where(label=label)
        synthetic = verdicts_of(real, None, judge.channels, label, ref.angles_deg, ref.lengths, None,
                                {DEFAULT_LEVEL: 0})
        out[label] = {"demos": demos.get(label), "commands_medium": round(float(commands[DEFAULT_LEVEL].mean()), 3),
                      "executed_medium": round(run_exec[label]["robustness"][DEFAULT_LEVEL], 3),
                      "synthetic_demos_medium": round(float(synthetic[DEFAULT_LEVEL].mean()), 3)}
    return {"stop_rule": cfg.stop_rule, "noise_floor": cfg.noise_floor, "seed": cfg.seed, "classes": out}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path, help="finished teaching run folders")
    p.add_argument("--data", required=True, help="ICDL 2022 folder or motion file with a train/test split")
    p.add_argument("--samples", type=int, default=100, help="samples per class (default 100)")
    p.add_argument("--seed", type=int, default=0, help="sampling seed (default 0, as evaluate's)")
    # 100: with 20 a pass rate of .92 reads anywhere in .80-1.00 (binomial SD .06); 100 take 15 s a run
    p.add_argument("--executed", type=int, default=100, help="samples per class replayed in MuJoCo (default 100)")
    args = p.parse_args()
    data = load_dataset(args.data).where(split="train")
    real = Intervals.fit(data.angles_deg, data.lengths, data.labels)
    sim = PepperSimulator()
    print(json.dumps({str(run): score_run(run, real, args.samples, args.seed, args.executed, sim)
                      for run in args.runs}, indent=2))


if __name__ == "__main__":
    main()
