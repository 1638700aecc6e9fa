"""`pepper-imitate grid`: a hyperparameter grid search, each trial a train run, on a process pool or Ray Tune."""

from __future__ import annotations

import argparse

from experiments.grid.options import add_backend_arguments, backend_options


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `grid`."""
    p = subparsers.add_parser(
        "grid",
        help="hyperparameter grid search (local process pool or Ray Tune)",
        description="Expand a YAML grid spec (latent size, layers, heads, optimiser, batch size, repetitions, "
        "strategy, seeds) into train runs, run those not finished yet, and write results.csv / results.json "
        "(robustness, diversity, class success at S5-S20, final test loss, time) naming the best config per "
        "strategy. An interrupted grid resumes: rerun the same command.",
    )
    p.add_argument("config", metavar="CONFIG.yaml", help="grid spec (see experiments/configs/grid_small.yaml)")
    add_backend_arguments(p)
    p.add_argument("--data", default=None, help="dataset folder or motion file (overrides the spec's `data`)")
    p.add_argument("--out", required=True, metavar="DIR", help="grid folder (trials/, results.csv, results.json)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from experiments.grid.run import run_grid
    from experiments.grid.spec import load_grid_spec
    from experiments.grid.table import format_best

    options = backend_options(args)
    spec = load_grid_spec(args.config, data=args.data)
    outcome = run_grid(spec, args.out, **options)
    print(f"{args.out}: {len(outcome.rows)} trials ({outcome.ran} run now, {outcome.skipped} already finished); "
          "results.csv, results.json")
    print(format_best(outcome.best, spec.level))
    return 0
