"""`pepper-imitate train DATA --strategy S [--classes a,b] [--config cfg.yaml] [--seed N] --out RUN`."""

from __future__ import annotations

import argparse

from vae.config import STRATEGIES


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``train`` subcommand."""
    p = subparsers.add_parser("train", help="train a learner on a dataset's train split, evaluating after each demo")
    p.add_argument("data", help="ICDL 2022 folder or motion file (.npz) with a train/test split")
    p.add_argument("--strategy", required=True, choices=STRATEGIES, help="incremental strategy")
    p.add_argument("--classes", default=None, help="comma-separated class order (default: the data's order)")
    p.add_argument("--config", default=None, help="learner YAML (sections model, train, strategy)")
    p.add_argument("--seed", type=int, default=0, help="seed of initialisation, demo order and evaluation")
    p.add_argument("--samples", type=int, default=100, help="prior samples per class for robustness (paper: 100)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--out", required=True, help="run folder: report.json, checkpoint/, plots")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Load the data and config, run the training, print the summary."""
    from experiments.config_io import load_learner_config
    from experiments.train_run import load_dataset, run_training, summary_table

    data = load_dataset(args.data)
    configs = load_learner_config(args.config) if args.config else {}
    classes = [c.strip() for c in args.classes.split(",") if c.strip()] if args.classes else None
    if classes is not None:
        missing = [c for c in classes if c not in data.classes]
        if missing:
            raise ValueError(f"--classes: {missing[0]!r} is not a class of {args.data} (classes {data.classes})")
    if args.samples < 2:
        raise ValueError(f"--samples: must be >= 2 (diversity needs pairs), got {args.samples}")
    report = run_training(data, args.strategy, model_cfg=configs.get("model"), train_cfg=configs.get("train"),
                          strategy_cfg=configs.get("strategy"), classes=classes, seed=args.seed, out=args.out,
                          n_samples=args.samples, plots=not args.no_plots)
    print(summary_table(report))
    print(f"wrote {args.out}/report.json ({report['timing']['wall_s']:.1f} s)")
    return 0
