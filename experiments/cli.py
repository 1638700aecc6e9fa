"""The `pepper-imitate` console script: discovers the subcommands in `experiments.commands`."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from experiments import commands


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with one subparser per module of `experiments.commands`."""
    parser = argparse.ArgumentParser(
        prog="pepper-imitate",
        description="Feedback-driven incremental imitation learning for a simulated Pepper.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        module.add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Parse arguments and run the chosen subcommand; errors of bad input exit with status 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError) as exc:
        print(f"pepper-imitate {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
