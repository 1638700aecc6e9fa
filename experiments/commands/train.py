"""`pepper-imitate train DATA --strategy S [--classes a,b] [--config cfg.yaml] [--seed N] --out RUN`: the paper's
learning-curve protocol in the session loop (every training demonstration, judged after each)."""

from __future__ import annotations

import argparse
from pathlib import Path

from experiments.errors import ExperimentError
from experiments.run.config import FIELD_DEFAULTS, TRAIN_DEFAULTS, RunConfig
from vae.config import STRATEGIES

# RunConfig's defaults, a training run's where they differ (the options' defaults).
_DEFAULTS = {**FIELD_DEFAULTS, **TRAIN_DEFAULTS}


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``train`` subcommand."""
    p = subparsers.add_parser("train", help="train a learner on a dataset's train split, evaluating after each demo")
    p.add_argument("data", nargs="?", help="ICDL 2022 folder or motion file (.npz) with a train/test split")
    p.add_argument("--strategy", choices=STRATEGIES, help="incremental strategy")
    p.add_argument("--classes", default=None, help="comma-separated class order (default: the data's order)")
    p.add_argument("--config", default=None, help="learner YAML (sections model, train, replay)")
    p.add_argument("overrides", nargs="*", metavar="SECTION.FIELD=VALUE",
                   help="learner settings over --config's, e.g. train.lr=0.001 replay.replay_ratio=0.5")
    d = _DEFAULTS
    p.add_argument("--seed", type=int, default=d["seed"],
                   help=f"seed of initialisation, demo order and evaluation (default {d['seed']})")
    p.add_argument("--samples", type=int, default=d["n_samples"],
                   help=f"prior samples per class for robustness (default {d['n_samples']}, the paper's)")
    p.add_argument("--temperature", type=float, default=d["temperature"],
                   help=f"latent and phase spread of the judged samples (0: the class template; default "
                   f"{d['temperature']})")
    p.add_argument("-k", "--executed", type=int, default=d["n_executed"],
                   help=f"of those, how many are replayed in MuJoCo and scored as executed (default {d['n_executed']})")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--checkpoints", choices=("step", "class"), default=d["checkpoints"],
                   help=f"checkpoint after every demonstration or only when a class ends (default {d['checkpoints']}: "
                   "a killed run resumes from the last finished class)")
    p.add_argument("--out", help="run folder: report.json, summary.md, report.html, checkpoint/, plots/")
    p.add_argument("--resume", metavar="RUN", help="continue an interrupted run with its own settings")
    p.add_argument("--quiet", action="store_true", help="no progress (the summary is still printed)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Check the data and settings, run the curriculum, print the summary."""
    import time

    from experiments.config_io import learner_document
    from experiments.run.session import resume_run, start_run
    from experiments.run.sources import load_dataset

    start = time.perf_counter()
    if args.resume:
        if args.data or args.out or args.strategy or args.config or args.overrides:
            raise ExperimentError(f"--resume {args.resume}: the run keeps its own settings; drop DATA, --strategy, "
                                  "--out, --config and the overrides")
        report = resume_run(args.resume, progress=not args.quiet)
        out = args.resume
    else:
        if not (args.data and args.strategy and args.out):
            raise ExperimentError("train: DATA, --strategy and --out are needed (or --resume RUN)")
        learner = learner_document(args.config, args.overrides)  # settings checked before the data is read
        data = load_dataset(args.data)
        classes = [c.strip() for c in args.classes.split(",") if c.strip()] if args.classes else data.classes
        missing = [c for c in classes if c not in data.classes]
        if missing:
            raise ExperimentError(f"--classes: {missing[0]!r} is not a class of {args.data} (classes {data.classes})")
        cfg = RunConfig(**TRAIN_DEFAULTS | {"n_executed": args.executed, "checkpoints": args.checkpoints},
                        data=str(Path(args.data).resolve()), classes=tuple(classes), strategy=args.strategy,
                        seed=args.seed, n_samples=args.samples, temperature=args.temperature, plots=not args.no_plots,
                        learner=learner)
        report = start_run(cfg, args.out, progress=not args.quiet)
        out = args.out
    print(report["summary"]["table"])
    print(f"wrote {out}/report.json ({time.perf_counter() - start:.1f} s)")
    return 0
