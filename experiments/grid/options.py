"""The command-line options that `grid` and `reproduce` share: where the trials run."""

from __future__ import annotations

import argparse
from typing import Any

from experiments.errors import ExperimentError

BACKENDS = ("local", "ray")  # where the trials run (`experiments.grid.backends`); here for a light CLI start-up


def add_backend_arguments(parser: argparse.ArgumentParser) -> None:
    """--backend, --workers, --address."""
    parser.add_argument("--backend", choices=BACKENDS, default="local",
                        help="local: a process pool over the cores (default); ray: Ray Tune "
                        "(pip install '.[distributed]')")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="parallel trials (default: the CPU count locally; all the cluster's CPUs with ray)")
    parser.add_argument("--address", default=None,
                        help="Ray cluster address (e.g. auto or ray://host:10001); default: a local Ray instance")


def backend_options(args: argparse.Namespace) -> dict[str, Any]:
    """The parsed backend options as keyword arguments of `experiments.grid.run.run_trials`."""
    if args.address is not None and args.backend != "ray":
        raise ExperimentError(f"--address {args.address!r} needs --backend ray")
    return {"backend": args.backend, "workers": args.workers, "address": args.address}
