"""`pepper-imitate reproduce`: the paper's Table I and Fig. 4-6 over seeds, and paper_comparison.md."""

from __future__ import annotations

import argparse

from experiments.grid.options import add_backend_arguments, backend_options


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `reproduce`."""
    p = subparsers.add_parser(
        "reproduce",
        help="reproduce the paper's Table I and Fig. 4-6 on the real dataset, mean +- std over seeds",
        description="Run the paper's experiments (Table I: batch 1 vs 5; Fig. 4: optimisers and latent sizes; "
        "Fig. 5: class-specific VAEs; Fig. 6: naive vs replay-continuous vs replay-after) once per seed on the "
        "ICDL 2022 data, then write table1.md, fig4-6.png, reproduction.json and paper_comparison.md. "
        "Resumes like `grid`.",
    )
    p.add_argument("--seeds", type=int, default=5, help="seeds per configuration (default 5)")
    p.add_argument("--data", default=None,
                   help="ICDL 2022 folder or motion file (default: the shared dataset, ../shared)")
    p.add_argument("--config", default=None, metavar="FILE.yaml",
                   help="experiments to run (default: experiments/configs/reproduce.yaml)")
    p.add_argument("--demos", type=int, default=None, metavar="N",
                   help="training demonstrations per class (default: all; fewer for a quick look)")
    add_backend_arguments(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from experiments.grid.spec import resolve_data
    from experiments.reproduce.run import load_reproduce_config, reproduce

    options = backend_options(args)
    config = load_reproduce_config(args.config, demos=args.demos)
    data = resolve_data(args.data, Path.cwd(), "--data")
    summary = reproduce(config, data, args.out, seeds=args.seeds, **options)
    print(f"{args.out}: {summary['trials']} trials over {args.seeds} seed(s) in {summary['wall_s']:.0f} s; "
          "table1.md, fig4.png, fig5.png, fig6.png, tradeoff.png, reproduction.json, paper_comparison.md")
    return 0
