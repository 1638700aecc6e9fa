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
    from pathlib import Path

    import numpy as np

    from experiments.export_naoqi import run_context
    from experiments.run.channels import Channels
    from pepper_sim.files.motion_file import Motions, write_motions
    from vae.config import check_budget
    from vae.strategies import Strategy

    if args.n < 1:
        raise ExperimentError(f"-n: must be >= 1, got {args.n}")
    check_temperature(args.temperature, "--temperature")
    checkpoint, _, fps, _, representation = run_context(Path(args.run), None)
    learner = Strategy.load(checkpoint)
    check_budget(learner.model_cfg, args.n, "-n")
    x, lengths = learner.sample(args.label, args.n, args.seed, temperature=args.temperature)
    deg, flags = Channels(bool(learner.model_cfg.flag_channels), representation).decode(x, lengths)
    valid = np.arange(deg.shape[1])[None, :, None] < lengths[:, None, None]
    motions = Motions(angles_deg=np.where(valid, deg, 0.0).astype(np.float32), lengths=lengths,
                      labels=np.full(args.n, args.label), fps=fps, source=args.out, representation=representation,
                      hand_open=None if flags is None else flags[..., 2:] & valid)
    write_motions(args.out, motions)
    print(f"wrote {args.n} samples of {args.label!r} to {args.out}")
    return 0
