"""`pepper-imitate teach`: the feedback-driven teaching loop (demonstrate, learn, perform, judge, repeat)."""

from __future__ import annotations

import argparse
from pathlib import Path

from experiments.errors import ExperimentError
from experiments.run.config import (
    BALANCE_CENTRES,
    FIELD_DEFAULTS,
    FLAG_SETTINGS,
    FLOOR_SETTINGS,
    STOP_RULES,
    RunConfig,
)
from pepper_sim.retarget.methods import METHODS
from vae.config import STRATEGIES

_DEFAULTS = FIELD_DEFAULTS
# CLI option -> RunConfig field (options left out keep the config's default).
_OPTIONS = {
    "classes": "classes",
    "strategy": "strategy",
    "target": "target",
    "consecutive": "consecutive",
    "min_diversity": "min_diversity",
    "max_demos": "max_demos",
    "samples": "n_samples",
    "temperature": "temperature",
    "executed": "n_executed",
    "seed": "seed",
    "data": "data",
    "specs": "specs",
    "retarget": "retarget",
    "flag_channels": "flag_channels",
    "stop_rule": "stop_rule",
    "balance_centre": "balance_centre",
    "noise_floor": "noise_floor",
}


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `teach`."""
    p = subparsers.add_parser(
        "teach",
        help="run the feedback-driven teaching loop on the simulated Pepper",
        description="Teach the simulated Pepper class after class: one demonstration, one learner update, "
        "class-conditioned samples performed in MuJoCo and judged, until the class is learned. Writes "
        "report.json, report.html, summary.md, plots, three-panel videos and a checkpoint after every demonstration.",
    )
    d = _DEFAULTS
    p.add_argument("--classes", type=lambda s: tuple(c.strip() for c in s.split(",") if c.strip()),
                   help=f"comma-separated curriculum (default {','.join(d['classes'])})")
    p.add_argument("--strategy", choices=STRATEGIES, help=f"incremental strategy (default {d['strategy']})")
    p.add_argument("--target", type=float, help=f"medium robustness that ends a class (default {d['target']})")
    p.add_argument("--consecutive", type=int,
                   help=f"demonstrations in a row at the target (default {d['consecutive']})")
    p.add_argument("--min-diversity", type=float,
                   help=f"diversity a class's samples need before it ends (default {d['min_diversity']})")
    p.add_argument("--max-demos", type=int, help=f"most demonstrations per class (default {d['max_demos']})")
    p.add_argument("--samples", type=int, help=f"samples scored as commands (default {d['n_samples']})")
    p.add_argument("--temperature", type=float,
                   help=f"latent and phase spread of the samples (0: the class template; default {d['temperature']})")
    p.add_argument("-k", "--executed", type=int,
                   help=f"samples replayed in MuJoCo and scored as executed (default {d['n_executed']})")
    p.add_argument("--seed", type=int, help=f"seed of the whole run (default {d['seed']})")
    p.add_argument("--data", metavar="DIR|motions.npz",
                   help="real demonstrations (ICDL 2022 folder or motion file with a split), in their order")
    p.add_argument("--specs", metavar="DIR", help="synthetic only: a folder of your own class specs (*.yaml), added "
                   "to the shipped ones (pepper_sim/specs/README.md)")
    p.add_argument("--config", metavar="LEARNER.yaml", help="learner settings (model/train/replay sections)")
    p.add_argument("overrides", nargs="*", metavar="SECTION.FIELD=VALUE",
                   help="learner settings over --config's, e.g. train.lr=0.001 model.latent_dim=16")
    p.add_argument("--judge-demos", type=_pair(int, ","), metavar="FIT,HELD",
                   help="synthetic only: judge demonstrations per class that fit the intervals and that are held "
                   f"out (default {d['reference_demos']},{d['heldout_demos']})")
    p.add_argument("--retarget", choices=METHODS,
                   help=f"retargeting of the performed samples: 3d (joints whose frontal-plane picture shows the "
                   f"planar angles) or planar (arms in the frontal plane) (default {d['retarget']})")
    p.add_argument("--flag-channels", choices=FLAG_SETTINGS,
                   help="the learner also learns the forearm's side and the hands per frame: auto (default) for "
                   "frontal motions (the synthetic demonstrator, demo --out files), not for the dataset's columns "
                   "(the ICDL data: the paper's learner)")
    p.add_argument("--stop-rule", choices=STOP_RULES,
                   help="generalize (default): a class also ends only once its samples are centred on the person's "
                   "held-out demonstrations (evaluation/README.md, Generalization); paper: the intervals alone")
    p.add_argument("--balance-centre", choices=BALANCE_CENTRES,
                   help="where the generalize rule lets the samples' centre sit: median-or-mean (default), a band of "
                   "the person's ranks around either; median: around the median alone")
    p.add_argument("--noise-floor", choices=FLOOR_SETTINGS,
                   help="no interval of the judge narrower than the angle extraction resolves: auto (default) on in "
                   "teaching runs")
    p.add_argument("--video-size", type=_pair(int, "x"), metavar="WxH",
                   help=f"size of each video panel (default {d['video_width']}x{d['video_height']})")
    p.add_argument("--no-video", action="store_true", help="skip the videos")
    p.add_argument("--out", metavar="RUN", help="run folder (default runs/<timestamp>)")
    p.add_argument("--resume", metavar="RUN", help="continue an interrupted run (of teach or train) with its own "
                   "settings")
    p.add_argument("--quiet", action="store_true", help="no progress bar (the summary is still printed)")
    p.set_defaults(func=_run)


def _pair(kind: type, sep: str):
    """argparse type for "A<sep>B" -> (A, B)."""
    def parse(text: str) -> tuple:
        parts = text.split(sep)
        if len(parts) != 2:
            raise argparse.ArgumentTypeError(f"expected two values separated by {sep!r}, got {text!r}")
        try:
            return tuple(kind(p) for p in parts)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from None
    return parse


def _run(args: argparse.Namespace) -> int:
    given = {field: getattr(args, opt) for opt, field in _OPTIONS.items() if getattr(args, opt) is not None}
    for path in ("data", "specs"):  # resolved: a resumed run finds them from any folder
        if getattr(args, path) is not None:
            given[path] = str(Path(getattr(args, path)).resolve())
    if args.config is not None or args.overrides:
        from experiments.config_io import learner_document

        given["learner"] = learner_document(args.config, args.overrides)
    if args.judge_demos is not None:
        given["reference_demos"], given["heldout_demos"] = args.judge_demos
    if args.video_size is not None:
        given["video_width"], given["video_height"] = args.video_size
    from experiments.run.session import default_run_dir, resume_run, start_run  # after the inputs: a bad one is quick

    if args.resume:
        extra = sorted(given) + [opt for opt in ("out", "no_video", "config", "overrides") if getattr(args, opt)]
        if extra:
            raise ExperimentError(f"--resume {args.resume}: the run keeps its own settings; drop option {extra[0]!r}")
        run_dir = args.resume
        report = resume_run(run_dir, progress=not args.quiet)
    else:
        if args.no_video:
            given["videos"] = False
        cfg = RunConfig(**given)
        run_dir = args.out or default_run_dir()
        report = start_run(cfg, run_dir, progress=not args.quiet)
    print(report["summary"]["table"])
    print(f"run folder: {run_dir}")
    return 0
