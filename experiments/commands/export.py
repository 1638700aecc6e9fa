"""`pepper-imitate export`: a learned action as the arguments of NAOqi's ALMotion.angleInterpolation."""

from __future__ import annotations

import argparse

from pepper_sim.retarget.methods import METHODS


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `export`."""
    p = subparsers.add_parser(
        "export",
        help="export a learned action for a real Pepper (ALMotion.angleInterpolation JSON)",
        description="Sample actions of one class from a run's final checkpoint (teach, train or grid trial run "
        "folder), execute them on the "
        "simulated Pepper through the safety layer, and write what passed it as names, angleLists (rad), "
        "timeLists (s) and isAbsolute for ALMotion.angleInterpolation.",
    )
    p.add_argument("run", metavar="RUN", help="run folder: of teach or train (--out RUN), or a grid's trials/<id>/run")
    p.add_argument("--label", required=True, help="class to perform, e.g. wave")
    p.add_argument("-n", type=int, default=1, help="actions played back to back (1..100, default 1)")
    p.add_argument("--seed", type=int, default=0, help="sampling seed (default 0)")
    p.add_argument("--lead-in", type=float, default=None, metavar="S",
                   help="seconds (at most 60) to reach the first key frame from home (default: the simulator's "
                   "lead-in, a cosine ease at a quarter of the velocity limits, at least 0.3 s, plus 0.3 s of holding; "
                   "a shorter value than the velocity limits allow is stretched, with a warning)")
    p.add_argument("--retarget", default=None, choices=METHODS,
                   help="retargeting: 3d (ElbowYaw and the shoulders lean the arm so the picture shows the planar "
                   "angles) or planar (arms in the frontal plane) (default: the run's own, 3d)")
    p.add_argument("--out", required=True, metavar="FILE.json", help="output JSON")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from experiments.export_naoqi import export_action
    from pepper_sim.files.atomic_io import write_json

    doc = export_action(args.run, args.label, n=args.n, seed=args.seed, lead_in_s=args.lead_in, method=args.retarget)
    write_json(args.out, doc)
    s = doc["safety"]
    print(f"{args.out}: {args.label}, {len(doc['timeLists'][0])} key frames over {doc['timeLists'][0][-1]:.1f} s, "
          f"safety layer: {'nothing changed' if s['safe'] else 'clamped/limited (see safety in the file)'}")
    return 0
