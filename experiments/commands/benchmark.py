"""`pepper-imitate benchmark`: strategies x seeds x class orders of teaching runs, on a process pool or Ray Tune."""

from __future__ import annotations

import argparse
from pathlib import Path

from experiments.grid.options import add_backend_arguments, backend_options


def _names(text: str) -> tuple[str, ...]:
    return tuple(x.strip() for x in text.split(",") if x.strip())


def _ints(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(x) for x in _names(text))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from None


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `benchmark`."""
    p = subparsers.add_parser(
        "benchmark",
        help="continual imitation benchmark: strategies x seeds x class orders",
        description="Teach a curriculum (default: every shipped class spec) once per strategy, seed and class "
        "order, and tabulate the accuracy matrix, average accuracy, forgetting, backward transfer, demonstrations "
        "per class, executed and safety rates, wall time and memory (benchmark.json, benchmark.md, benchmark.html, "
        "plots/). An interrupted benchmark resumes: rerun the same command.",
    )
    p.add_argument("--classes", type=_names, help="comma-separated curriculum (default: every class of "
                   "pepper_sim/specs/*.yaml and --specs, or of --data)")
    p.add_argument("--strategies", type=_names, help="comma-separated strategies (default replay-continuous,"
                   "exemplar-replay,joint,naive)")
    p.add_argument("--seeds", type=_ints, help="comma-separated seeds (default 0)")
    p.add_argument("--orders", type=int, help="class orders: the given one and seeded permutations (default 2)")
    p.add_argument("--order-seed", type=int, help="seed of the permutations (default 0)")
    p.add_argument("--data", metavar="DIR|motions.npz", help="recorded demonstrations with a split instead of the "
                   "synthetic demonstrator")
    p.add_argument("--specs", metavar="DIR", help="synthetic only: a folder of your own class specs (*.yaml), added "
                   "to the shipped ones (pepper_sim/specs/README.md)")
    p.add_argument("--max-demos", type=int, help="most demonstrations per class (default 20)")
    p.add_argument("--consecutive", type=int, help="demonstrations in a row at the target (default 2)")
    p.add_argument("--samples", type=int, help="samples judged per class (default 100)")
    p.add_argument("-k", "--executed", type=int, help="samples replayed in MuJoCo (default 10)")
    p.add_argument("--judge-demos", type=_ints, metavar="FIT,HELD",
                   help="synthetic only: judge demonstrations per class that fit the intervals and held out "
                   "(default 20,10)")
    p.add_argument("--exemplars", type=int, help="exemplar-replay: demonstrations stored per class (default 5)")
    add_backend_arguments(p)
    p.add_argument("--out", required=True, metavar="DIR", help="benchmark folder")
    p.set_defaults(func=_run)


_OPTIONS = {"classes": "classes", "strategies": "strategies", "seeds": "seeds", "orders": "orders",
            "order_seed": "order_seed", "max_demos": "max_demos", "consecutive": "consecutive",
            "samples": "n_samples", "executed": "n_executed", "exemplars": "exemplars_per_class"}


def _run(args: argparse.Namespace) -> int:
    from experiments.benchmark.plan import BenchmarkPlan, data_classes, shipped_classes
    from experiments.benchmark.run import run_benchmark
    from experiments.errors import ExperimentError

    options = backend_options(args)
    given = {field: getattr(args, opt) for opt, field in _OPTIONS.items() if getattr(args, opt) is not None}
    for path in ("data", "specs"):  # resolved: a rerun finds them from any folder
        if getattr(args, path) is not None:
            given[path] = str(Path(getattr(args, path)).resolve())
    if args.judge_demos is not None:
        if len(args.judge_demos) != 2:
            raise ExperimentError(f"--judge-demos {args.judge_demos}: expected FIT,HELD")
        given["reference_demos"], given["heldout_demos"] = args.judge_demos
    if "classes" not in given:
        given["classes"] = data_classes(given["data"]) if "data" in given else shipped_classes(given.get("specs"))
    plan = BenchmarkPlan(**given)
    doc = run_benchmark(plan, args.out, **options)
    print(doc["table"])
    print(f"{args.out}: {doc['runs']} runs ({doc['ran']} run now); benchmark.json, benchmark.md, benchmark.html, "
          "plots/")
    return 0
