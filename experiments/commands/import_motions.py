"""`pepper-imitate import`: ICDL 2022 folders or OpenPose JSON folders -> the canonical motion file."""

from __future__ import annotations

import argparse

from pepper_sim.files.motion_file import FPS

FORMATS = ("icdl2022", "openpose")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `import`."""
    p = subparsers.add_parser(
        "import",
        help="import demonstrations (ICDL 2022 pickles or OpenPose JSON) into a motion file",
        description="Read demonstrations through the restricted unpickler (icdl2022: traindata|testdata/"
        "<label>_<i>/poses.pkl, split filled from the folder) or from OpenPose --write_json folders (one JSON "
        "per frame, COCO-18 or BODY_25; missing keypoints interpolated) and write the motion file atomically.",
    )
    p.add_argument("src", metavar="SRC", help="ICDL 2022 root, or an OpenPose folder (or a folder of them)")
    p.add_argument("--format", required=True, choices=FORMATS, help="layout of SRC")
    p.add_argument("--label", help="class label (openpose: for every sequence; icdl2022: keep only this class)")
    p.add_argument("--fps", type=float, default=FPS,
                   help=f"frame rate of OpenPose input (default {FPS:g}, the paper's)")
    p.add_argument("--representation", choices=("dataset", "frontal"), default="dataset",
                   help="openpose: the dataset's columns (default) or the frontal ones (arms over the head, the "
                   "forearm's side: pepper_sim/files/pose_angles.py)")
    p.add_argument("--out", required=True, metavar="MOTIONS.npz", help="motion file to write")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Import, validate everything, then write the motion file; nothing is written on error."""
    from pathlib import Path

    from experiments.errors import ExperimentError
    from pepper_sim.files.importers import load_icdl2022, load_openpose
    from pepper_sim.files.motion_file import write_motions

    out = Path(args.out)
    if out.suffix != ".npz":
        raise ExperimentError(f"{out}: field '--out': suffix {out.suffix!r} is not '.npz'")
    if args.format == "icdl2022":
        motions = load_icdl2022(args.src)
        if args.label is not None:
            motions = motions.where(label=args.label)
    else:
        motions = load_openpose(args.src, args.label, fps=args.fps, representation=args.representation)
    write_motions(out, motions)
    counts = ", ".join(f"{c} {int((motions.labels == c).sum())}" for c in motions.classes)
    splits = "" if motions.split is None else " (" + ", ".join(
        f"{s} {int((motions.split == s).sum())}" for s in dict.fromkeys(motions.split.tolist())) + ")"
    print(f"wrote {out}: {len(motions)} sequences{splits}; {counts}; T {int(motions.lengths.min())}.."
          f"{int(motions.lengths.max())} frames at {motions.fps:g} fps")
    return 0
