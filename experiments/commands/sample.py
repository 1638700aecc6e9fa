"""`pepper-imitate sample RUN --label L [-n N] [--seed N] [--temperature T] --out samples.npz` (a motion file in
degrees)."""

from __future__ import annotations

import argparse

from experiments.errors import ExperimentError
from experiments.run.config import N_SAMPLES
from vae.config import DEFAULT_TEMPERATURE, check_temperature


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``sample`` subcommand."""
    p = subparsers.add_parser("sample", help="draw class-conditioned samples from a trained run into a motion file")
    p.add_argument("run", help="run folder (of teach, train or a grid trial) or a learner checkpoint folder")
    p.add_argument("--label", required=True, help="class to sample")
    p.add_argument("-n", type=int, default=N_SAMPLES, help=f"number of samples (default {N_SAMPLES})")
    p.add_argument("--seed", type=int, default=0, help="sampling seed")
    p.add_argument("--temperature", type=float, default=DEFAULT_TEMPERATURE,
                   help="scale of the latent and phase spread: 0 = the class template, higher = more varied and "
                   f"less often inside the intervals (default {DEFAULT_TEMPERATURE}, the best trade-off measured)")
    p.add_argument("--out", required=True, help="output motion file (.npz)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Load the checkpoint, sample, write degrees."""
    import numpy as np

    from experiments.run.state import learner_dir
    from pepper_sim.files.motion_file import Motions, write_motions
    from vae.config import check_budget
    from vae.data import denormalize
    from vae.strategies import Strategy

    if args.n < 1:
        raise ExperimentError(f"-n: must be >= 1, got {args.n}")
    check_temperature(args.temperature, "--temperature")
    learner = Strategy.load(learner_dir(args.run))
    check_budget(learner.model_cfg, args.n, "-n")
    x, lengths = learner.sample(args.label, args.n, args.seed, temperature=args.temperature)
    motions = Motions(angles_deg=denormalize(x), lengths=lengths, labels=np.full(args.n, args.label),
                      source=args.out)
    write_motions(args.out, motions)
    print(f"wrote {args.n} samples of {args.label!r} to {args.out}")
    return 0
