"""`pepper-imitate stats`: feature intervals of a motion set, pass rates, cross-class rejection, Fig. 3."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from evaluation.coverage import NEAR_DUPLICATE_DEG, duplicates
from evaluation.diversity import diversity
from evaluation.intervals import DEFAULT_LEVEL, LEVELS, Intervals
from pepper_sim.files.motion_file import Motions
from pepper_sim.retarget.methods import DEFAULT_METHOD, METHODS

SYNTHETIC_SPLIT = (20, 10)  # train and test demonstrations per class without SRC (the dataset's split)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `stats`."""
    p = subparsers.add_parser(
        "stats",
        help="fit the feature intervals of a motion set and report pass and rejection rates",
        description="Fit the paper's intervals (min/max of each joint's mean and SD over each class's training "
        "demonstrations), print the Sample Accuracy of every class and split at the 3 tolerance levels, the "
        "cross-class rejection at medium and the diversity of the test demos; optionally draw the paper's "
        "Fig. 3 histograms and write the intervals. Duplicate and near-duplicate demonstrations (resampled-L2 below "
        f"{NEAR_DUPLICATE_DEG} deg) are listed.",
    )
    p.add_argument("src", metavar="MOTIONS.npz|DIR", nargs="?",
                   help="motion file or ICDL 2022 folder (none: the synthetic demonstrator performs --classes)")
    p.add_argument("--classes", metavar="LABELS", help="without SRC: the classes the synthetic demonstrator "
                   f"performs, {SYNTHETIC_SPLIT[0]} train and {SYNTHETIC_SPLIT[1]} test demonstrations each "
                   "(labels separated by commas, 'all' or 'all+extra' as for demo --label)")
    p.add_argument("--specs", metavar="DIR", help="without SRC: a folder of your own class specs, added to the "
                   "shipped ones")
    p.add_argument("--seed", type=int, default=0, help="without SRC: demonstrator seed (default 0)")
    p.add_argument("--plot", metavar="FIG3.png", help="write the per-class histograms of means and SDs")
    p.add_argument("--out", metavar="INTERVALS.json", help="write the intervals (with these statistics)")
    p.add_argument("--executed", action="store_true",
                   help="also replay every demonstration in MuJoCo and score the measured motion (planar angles "
                   "after the inverse retargeting) against the same intervals")
    p.add_argument("--retarget", choices=METHODS, default=DEFAULT_METHOD,
                   help="retargeting of --executed: 3d (default, the picture in 3D) or planar (arms in the frontal "
                   "plane)")
    p.set_defaults(func=run)


def synthetic_motions(classes: str, specs: str | None, seed: int) -> Motions:
    """The synthetic demonstrator's demonstrations of ``classes`` (`SYNTHETIC_SPLIT` train and test each)."""
    from experiments.commands.demo import select_labels
    from pepper_sim.demonstrator import Demonstrator, takes_to_motions

    train, test = SYNTHETIC_SPLIT
    demonstrator = Demonstrator(seed=seed, specs=specs)
    try:
        return Motions.concatenate([takes_to_motions(label, demonstrator.record(label, train + test),
                                                     ["train"] * train + ["test"] * test)
                                    for label in select_labels(classes, demonstrator.classes)])
    finally:
        demonstrator.close()


def fitting_set(motions: Motions) -> Motions:
    """The training split when the motions have one, else all of them."""
    return motions if motions.split is None else motions.where(split="train")


def _subset(motions: Motions, label: str, split: str) -> Motions | None:
    mask = motions.labels == label
    if split != "all":
        mask &= motions.split == split
    return motions.select(mask) if mask.any() else None


def motion_stats(motions: Motions, intervals: Intervals) -> dict[str, Any]:
    """Pass rates per class x split x level, cross-class rejection at medium, diversity of test vs train."""
    splits = ["all"] if motions.split is None else list(dict.fromkeys(motions.split.tolist()))
    pass_rates: dict[str, dict[str, dict[str, float]]] = {}
    diversities = {}
    for c in intervals.classes:
        parts = {s: m for s in splits if (m := _subset(motions, c, s)) is not None}
        pass_rates[c] = {s: {lv: intervals.sample_accuracy(c, m.angles_deg, m.lengths, lv) for lv in LEVELS}
                         for s, m in parts.items()}
        train, test = parts.get("train"), parts.get("test")
        if train is not None and test is not None and len(train) > 1 and len(test) > 1:
            diversities[c] = diversity(test.angles_deg, test.lengths, train.angles_deg, train.lengths)
    rejection = {
        judge: {other: 1.0 - intervals.sample_accuracy(judge, m.angles_deg, m.lengths, DEFAULT_LEVEL)
                for other in intervals.classes
                if other != judge and (m := _subset(motions, other, "all")) is not None}
        for judge in intervals.classes
    }
    stats: dict[str, Any] = {"pass_rates": pass_rates, "cross_class_rejection_medium": rejection,
                             "duplicates": duplicate_report(motions)}
    if diversities:
        stats["diversity_test_vs_train"] = diversities
    return stats


def sequence_names(motions: Motions) -> list[str]:
    """A name per sequence: ``<label>[<split>] #k``, k its position among that label and split (file order; in an
    ICDL folder the k-th training demo of a label is ``<label>_k``)."""
    splits = motions.split if motions.split is not None else np.full(len(motions), "all")
    seen: dict[tuple[str, str], int] = {}
    names = []
    for label, split in zip(motions.labels.tolist(), splits.tolist(), strict=True):
        k = seen.get((label, split), 0)
        seen[(label, split)] = k + 1
        names.append(f"{label}[{split}] #{k}")
    return names


def duplicate_report(motions: Motions) -> list[dict[str, Any]]:
    """The duplicate and near-duplicate pairs of `evaluation.coverage.duplicates`, with the sequences' names."""
    names = sequence_names(motions)
    return [pair | {"a": names[pair["a"]], "b": names[pair["b"]]}
            for pair in duplicates(motions.angles_deg, motions.lengths)]


def executed_motions(motions: Motions, method: str = DEFAULT_METHOD) -> Motions:
    """Replay every sequence on the simulated Pepper (``method`` retargeting, safety layer included): the
    measured planar angles."""
    from pepper_sim.sim.execute import execute_motions, measured_motions

    return measured_motions(motions, execute_motions(motions, method=method), f"{motions.source} (executed)")


def executed_hints(executed: Motions, intervals: Intervals) -> dict[str, str]:
    """Per class, what keeps the executed demonstrations out of their intervals at medium."""
    from evaluation.failures import describe_failures, failure_breakdown

    return {c: describe_failures(failure_breakdown(intervals, c, m.angles_deg, m.lengths, DEFAULT_LEVEL))
            for c in intervals.classes if (m := _subset(executed, c, "all")) is not None}


def format_stats(stats: dict[str, Any], intervals: Intervals) -> str:
    """The statistics as the text table `stats` prints."""
    fitted = ", ".join(f"{c} {n}" for c, n in zip(intervals.classes, intervals.n_demos, strict=True))
    lines = [f"intervals fitted on: {fitted} demonstrations",
             "sample accuracy     " + "".join(f"{lv:>10}" for lv in LEVELS)]
    for c, per_split in stats["pass_rates"].items():
        for s, rates in per_split.items():
            lines.append(f"  {c:<8} {s:<8} " + "".join(f"{rates[lv]:>10.2f}" for lv in LEVELS))
    lines.append("cross-class rejection at medium (fraction of OTHER's demos rejected by JUDGE's intervals)")
    for judge, row in stats["cross_class_rejection_medium"].items():
        lines.append(f"  judge {judge:<8} " + "  ".join(f"{o} {v:.2f}" for o, v in row.items()))
    if "executed_pass_rates" in stats:
        lines.append("executed in MuJoCo, sample accuracy of the measured motion")
        for c, per_split in stats["executed_pass_rates"].items():
            for s, rates in per_split.items():
                lines.append(f"  {c:<8} {s:<8} " + "".join(f"{rates[lv]:>10.2f}" for lv in LEVELS))
        lines.extend(f"  {hint}" for hint in stats["executed_hints_medium"].values())
    pairs = [f"{p['a']} = {p['b']} (" + ("identical" if p["identical"] else f"{p['distance']:.2f} deg") + ")"
             for p in stats["duplicates"]]
    lines.append(f"duplicate demonstrations (resampled-L2 < {NEAR_DUPLICATE_DEG} deg): " + (", ".join(pairs) or "none"))
    if "diversity_test_vs_train" in stats:
        lines.append("diversity test vs train: " + "  ".join(
            f"{c} {v:.2f}" for c, v in stats["diversity_test_vs_train"].items()))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Load, fit, report; outputs are written only after everything was computed."""
    from evaluation.plots import FORMATS, plot_feature_histograms
    from experiments.errors import ExperimentError
    from pepper_sim.files.atomic_io import write_json

    if args.plot is not None and args.plot.rsplit(".", 1)[-1].lower() not in FORMATS:
        raise ExperimentError(f"{args.plot}: field '--plot': suffix is not one of {list(FORMATS)}")
    from pepper_sim.files.importers import load_motions

    if (args.src is None) == (args.classes is None):
        raise ExperimentError("field 'src': give a motion file or folder, or --classes for the synthetic demonstrator "
                              "(not both)")
    if args.src is not None and args.specs is not None:
        raise ExperimentError(f"{args.specs}: field '--specs': class specs are for the synthetic demonstrator "
                              "(--classes without SRC)")
    motions = load_motions(args.src) if args.src is not None else synthetic_motions(args.classes, args.specs,
                                                                                    args.seed)
    train = fitting_set(motions)
    intervals = Intervals.fit(train.angles_deg, train.lengths, train.labels)
    stats = motion_stats(motions, intervals)
    if args.executed:
        executed = executed_motions(motions, args.retarget)
        stats["executed_pass_rates"] = motion_stats(executed, intervals)["pass_rates"]
        stats["executed_hints_medium"] = executed_hints(executed, intervals)
    print(format_stats(stats, intervals))
    if args.plot is not None:
        plot_feature_histograms(train, args.plot)
        print(f"wrote {args.plot}")
    if args.out is not None:
        write_json(args.out, intervals.to_dict() | {"source": str(args.src or motions.source), "stats": stats})
        print(f"wrote {args.out}")
    return 0
