"""The `pepper-imitate` console script: discovers the subcommands in `experiments.commands`."""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import logging
import pkgutil
import sys
import traceback

import pepper_sim  # noqa: F401  (sets MUJOCO_GL and OPENBLAS_NUM_THREADS before numpy loads)
from experiments import commands
from experiments.config_io import OVERRIDE


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with one subparser per module of `experiments.commands`."""
    parser = argparse.ArgumentParser(
        prog="pepper-imitate",
        description="Feedback-driven incremental imitation learning for a simulated Pepper.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    verbosity = parser.add_mutually_exclusive_group()
    verbosity.add_argument("-v", "--verbose", "--debug", action="store_true",
                           help="log debug messages too (also other libraries' information)")
    verbosity.add_argument("-q", "--quiet-log", action="store_true", help="log warnings and errors only")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        module.add_parser(subparsers)
    return parser


# Expected failures: bad input (every project error is a ValueError), I/O such as a full disk, too large an input.
EXPECTED_ERRORS = (ValueError, OSError, MemoryError)


def out_of_memory(exc: BaseException) -> bool:
    """Whether ``exc`` is torch's report of an allocation that failed (a RuntimeError, CPU or GPU)."""
    torch = sys.modules.get("torch")  # only a run that imported torch can have hit its allocator
    if torch is not None and isinstance(exc, torch.OutOfMemoryError):
        return True
    return isinstance(exc, RuntimeError) and any(text in str(exc) for text in ("can't allocate memory",
                                                                                "out of memory"))


MAX_LINE = 500  # characters of an error message: a value it quotes is cut, the file and field before it stay


def error_line(exc: BaseException) -> str:
    """One line for an expected failure: the message (which names file, field and value) without line breaks."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    if len(text) > MAX_LINE:
        text = f"{text[:MAX_LINE]}... ({len(text)} characters)"
    if out_of_memory(exc):
        return f"out of memory in torch ({text[:160]}): the configured sizes or sample counts are too large"
    if isinstance(exc, MemoryError):
        return f"out of memory ({text}): the input or the configured sizes are too large"
    if isinstance(exc, OSError) and exc.filename is not None and str(exc.filename) not in text:
        return f"{exc.filename}: {text}"
    return text


def _version() -> str:
    try:
        return importlib.metadata.version("pepper-imitation")
    except importlib.metadata.PackageNotFoundError:
        return "unknown (not installed)"


# The project's loggers; the others (OpenGL, PIL, matplotlib, ...) log warnings only, unless -v.
PROJECT_LOGGERS = ("experiments", "pepper_sim", "vae", "evaluation")


def configure_logging(verbose: bool = False, quiet: bool = False) -> None:
    """Log records go to stderr with a time stamp; results stay on stdout."""
    # basicConfig adds a handler only where none is installed (a host program's or pytest's stay in place)
    logging.basicConfig(format="%(asctime)s %(levelname)s %(name)s: %(message)s", datefmt="%H:%M:%S")
    logging.getLogger().setLevel(logging.DEBUG if verbose else logging.WARNING)
    for name in PROJECT_LOGGERS:
        logging.getLogger(name).setLevel(logging.DEBUG if verbose else logging.WARNING if quiet else logging.INFO)


def main(argv: list[str] | None = None) -> int:
    """Parse arguments and run the chosen subcommand.

    Expected failures print one line and exit 2; anything else is a bug and keeps its traceback, with a hint.
    """
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    # SECTION.FIELD=VALUE overrides may stand anywhere after the command (argparse takes positionals in one run)
    overrides = [a for a in argv if OVERRIDE.match(a)]
    args = parser.parse_args([a for a in argv if not OVERRIDE.match(a)])
    if overrides:
        if not hasattr(args, "overrides"):
            parser.error(f"{args.command} takes no SECTION.FIELD=VALUE overrides, got {overrides[0]!r}")
        args.overrides = [*overrides, *args.overrides]
    configure_logging(args.verbose, args.quiet_log)
    try:
        return int(args.func(args) or 0)
    except EXPECTED_ERRORS as exc:
        print(f"pepper-imitate {args.command}: error: {error_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"pepper-imitate {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if out_of_memory(exc):  # torch's allocator failed: too large a configuration, not a bug
            print(f"pepper-imitate {args.command}: error: {error_line(exc)}", file=sys.stderr)
            return 2
        traceback.print_exc()
        print(f"pepper-imitate {args.command}: internal error (a bug, not bad input): please report it with the "
              "command line and the traceback above", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
