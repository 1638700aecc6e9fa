"""`pepper-imitate demo`: the synthetic demonstrator performs a class; angles extracted from its pixels."""

from __future__ import annotations

import argparse

from experiments.errors import ExperimentError


def parse_split(text: str | None, n: int | None) -> tuple[int, list[str] | None]:
    """``--split TRAIN,TEST`` and ``-n`` -> demonstrations per class and the split column (None without split)."""
    if text is None:
        return (20 if n is None else n), None
    parts = text.split(",")
    if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
        raise ExperimentError(f"field '--split': {text!r} is not TRAIN,TEST (two non-negative integers)")
    train, test = (int(p) for p in parts)
    if train + test < 1:
        raise ExperimentError(f"field '--split': {text!r} asks for no demonstration")
    if n is not None and n != train + test:
        raise ExperimentError(f"field '-n': {n} differs from --split {text!r} ({train + test} per class)")
    return train + test, ["train"] * train + ["test"] * test


def select_labels(text: str, classes: list[str]) -> list[str]:
    """``--label``: names, ``all`` (the specs of the real data's classes) or ``all+extra`` (every spec)."""
    from pepper_sim.files.importers import ICDL_CLASSES

    if text == "all+extra":
        return list(classes)
    if text == "all":
        real = [c for c in classes if c in ICDL_CLASSES]
        if not real:
            raise ExperimentError(f"field '--label': 'all' means {ICDL_CLASSES}, none of which has a spec here; "
                                  "use 'all+extra' for every spec")
        return real
    labels = [s.strip() for s in text.split(",")]
    unknown = [x for x in labels if x not in classes]
    if unknown:
        raise ExperimentError(f"field '--label': {unknown[0]!r} is not one of {classes}, 'all' or 'all+extra'")
    return labels


def check_outputs(out: str, video: str | None, video_suffixes: tuple[str, ...]) -> None:
    """The motion file must be ``.npz`` and the video one of ``video_suffixes``, before any work is done."""
    if not out.endswith(".npz"):
        raise ExperimentError(f"{out}: field '--out': the motion file must end in '.npz'")
    if video is not None and not video.lower().endswith(video_suffixes):
        raise ExperimentError(f"{video}: field '--video': suffix must be one of {video_suffixes}")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `demo`."""
    p = subparsers.add_parser(
        "demo",
        help="let the synthetic demonstrator perform classes and write the motion file (angles from pixels)",
        description="Generate seeded demonstrations from the class specs (pepper_sim/specs/*.yaml), render the "
        "stick figure from Pepper's head camera (CameraTop, 320x240), detect its joint markers with OpenCV and "
        "write the frontal angles (the dataset's continued past horizontal, signed elbows: pepper_sim/files/"
        "pose_angles.py), arm-up and hand-open flags as a motion file. Prints the extraction error "
        "against the generator's ground truth.",
    )
    p.add_argument("--label", help="class label, several separated by commas, 'all' (the classes of "
                   "the real data: dance, fly, wave) or 'all+extra' (every spec, e.g. clap too)")
    p.add_argument("-n", type=int, default=None, help="demonstrations per class (default 20)")
    p.add_argument("--seed", type=int, default=0, help="demonstrator seed (default 0)")
    p.add_argument("--split", metavar="TRAIN,TEST", help="mark the first TRAIN demos of each class train, the "
                   "next TEST test (e.g. 20,10)")
    p.add_argument("--specs", metavar="DIR", help="a folder of your own class specs (*.yaml), added to the shipped "
                   "ones (pepper_sim/specs/README.md)")
    p.add_argument("--preview", metavar="SPEC", help="instead of demonstrations, draw the template of classes (labels "
                   "or .yaml files, separated by commas; 'all' for every spec) as a contact sheet: --out SHEET.png")
    p.add_argument("--frames", type=int, default=6, help="--preview: frames per class (default 6)")
    p.add_argument("--scale", type=float, default=1.0, help="--preview: size of each frame against 320x240 "
                   "(default 1)")
    p.add_argument("--video", metavar="VIDEO.mp4", help="write the camera frames (.mp4 or .gif), detections drawn")
    p.add_argument("--out", required=True, metavar="MOTIONS.npz", help="motion file to write (--preview: SHEET.png)")
    p.set_defaults(func=run)


def preview_specs(text: str, specs: dict) -> list:
    """``--preview``: labels of ``specs``, 'all', or spec files (read on their own) -> the specs to draw."""
    from pepper_sim.demonstrator.spec import load_spec

    if text == "all":
        return list(specs.values())
    chosen = []
    for item in (s.strip() for s in text.split(",")):
        if item.endswith((".yaml", ".yml")):
            chosen.append(load_spec(item))
        elif item in specs:
            chosen.append(specs[item])
        else:
            raise ExperimentError(f"field '--preview': {item!r} is neither a spec file (.yaml) nor one of "
                                  f"{list(specs)}")
    return chosen


def run_preview(args: argparse.Namespace) -> int:
    """``--preview``: the contact sheet of the chosen specs' templates."""
    from pepper_sim.demonstrator.preview import contact_sheet, write_sheet
    from pepper_sim.demonstrator.spec import load_specs

    if args.label is not None or args.video is not None or args.split is not None or args.n is not None:
        raise ExperimentError("field '--preview': draws templates only; drop --label, --video, --split and -n")
    if not args.out.lower().endswith(".png"):
        raise ExperimentError(f"{args.out}: field '--out': the contact sheet must end in '.png'")
    chosen = preview_specs(args.preview, load_specs(args.specs))
    write_sheet(args.out, contact_sheet(chosen, args.frames, args.scale))
    print(f"wrote {args.out}: {len(chosen)} class{'es' if len(chosen) > 1 else ''} "
          f"({', '.join(s.label for s in chosen)}), "
          f"{args.frames} frames of each template")
    return 0


def run(args: argparse.Namespace) -> int:
    """Perform, validate, write; nothing is written on error."""
    import numpy as np

    from pepper_sim.demonstrator import Demonstrator, takes_to_motions
    from pepper_sim.demonstrator.overlay import draw_detections
    from pepper_sim.files.motion_file import Motions, write_motions
    from pepper_sim.sim.render import VIDEO_SUFFIXES, write_video

    if args.preview is not None:
        return run_preview(args)
    if args.label is None:
        raise ExperimentError("field '--label': required (or --preview SPEC for a contact sheet)")
    check_outputs(args.out, args.video, VIDEO_SUFFIXES)
    if args.n is not None and args.n < 1:
        raise ExperimentError(f"field '-n': {args.n} is not a positive integer")
    n, split = parse_split(args.split, args.n)
    demonstrator = Demonstrator(seed=args.seed, specs=args.specs)
    labels = select_labels(args.label, demonstrator.classes)
    parts, errors, frames = [], [], []
    for label in labels:
        takes = demonstrator.record(label, n, keep_frames=args.video is not None)
        parts.append(takes_to_motions(label, takes, split))
        errors += [t.errors_deg for t in takes]
        if args.video is not None:
            frames += [f for t in takes for f in draw_detections(t.frames, t.keypoints, label)]
    demonstrator.close()
    motions = Motions.concatenate(parts)
    write_motions(args.out, motions)
    err = np.concatenate(errors)
    print(f"wrote {args.out}: {len(motions)} demonstrations ({n} per class: {', '.join(labels)}), seed {args.seed}; "
          f"extraction error vs ground truth: median {np.median(err):.2f} deg, p95 {np.percentile(err, 95):.2f} deg, "
          f"max {err.max():.2f} deg")
    if args.video is not None:
        write_video(args.video, frames, fps=motions.fps)
        print(f"wrote {args.video}: {len(frames)} frames at {motions.fps:g} fps")
    return 0
