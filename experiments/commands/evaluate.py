"""`pepper-imitate evaluate RUN --data DATA [--samples 100] [--seed N] [--out eval.json]`."""

from __future__ import annotations

import argparse
import json

from experiments.errors import ExperimentError
from experiments.run.config import N_SAMPLES
from vae.config import DEFAULT_TEMPERATURE, check_temperature


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``evaluate`` subcommand."""
    p = subparsers.add_parser("evaluate", help="score a trained run on a dataset (robustness, diversity, ...)")
    p.add_argument("run", help="run folder (of teach, train or a grid trial) or a learner checkpoint folder")
    p.add_argument("--data", required=True, help="ICDL 2022 folder or motion file with a train/test split")
    p.add_argument("--samples", type=int, default=N_SAMPLES, help=f"prior samples per class (default {N_SAMPLES})")
    p.add_argument("--seed", type=int, default=0, help="sampling seed")
    p.add_argument("--temperature", type=float, default=DEFAULT_TEMPERATURE,
                   help=f"latent and phase spread of the samples (default {DEFAULT_TEMPERATURE})")
    p.add_argument("--out", default=None, help="write the metrics as JSON here (default: print)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Judge the learner's classes against the data's training intervals and test demos."""
    from evaluation.intervals import Intervals
    from experiments.run.channels import Channels
    from experiments.run.judge import LearnerEvaluator
    from experiments.run.sources import load_dataset
    from experiments.run.state import learner_dir
    from pepper_sim.files.atomic_io import write_json
    from vae.strategies import Strategy

    data = load_dataset(args.data)
    learner = Strategy.load(learner_dir(args.run))
    train, test = data.where(split="train"), data.where(split="test")
    missing = [c for c in learner.classes if c not in train.classes]
    if missing:
        raise ExperimentError(f"{args.data}: class {missing[0]!r} of the run has no training demos to judge against")
    if args.samples < 2:
        raise ExperimentError(f"--samples: must be >= 2, got {args.samples}")
    intervals = Intervals.fit(train.angles_deg, train.lengths, train.labels)
    check_temperature(args.temperature, "--temperature")
    # a learner with flag channels sees the data's demonstrations with them (`experiments.run.channels`)
    channels = Channels(bool(learner.model_cfg.flag_channels), data.representation)
    metrics = LearnerEvaluator(intervals, train, test, n_samples=args.samples, seed=args.seed,
                               temperature=args.temperature, channels=channels)(learner)
    result = {"run": str(args.run), "data": str(args.data), "strategy": learner.name, "classes": learner.classes,
              **metrics}
    print(metrics_table(result))
    if args.out:
        write_json(args.out, result)
        print(f"wrote {args.out}")
    else:
        print(json.dumps(result, indent=2))
    return 0


def metrics_table(result: dict) -> str:
    """Markdown table per class: robustness at the three levels, diversity, coverage, novelty, class success."""
    lines = ["| class | robustness d / m / e | diversity | coverage (top share) | novelty | class success "
             "| test loss |", "|---|---:|---:|---:|---:|---:|---:|"]
    for label in result["classes"]:
        rob = result["robustness"][label]
        loss = result["test_loss"].get(label)
        lines.append(f"| {label} | {rob['difficult']:.2f} / {rob['medium']:.2f} / {rob['easy']:.2f} | "
                     f"{result['diversity'][label]:.2f} | {result['coverage'][label]} "
                     f"({100 * result['top_share'][label]:.0f} %) | {result['novelty'][label]:.1f} | "
                     f"{result['class_success'].get(label, float('nan')):.2f} | "
                     f"{'-' if loss is None else f'{loss:.2f}'} |")
    return "\n".join(lines)
