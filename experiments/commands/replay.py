"""`pepper-imitate replay`: retarget, filter and execute a motion file in MuJoCo; write a video and a report."""

from __future__ import annotations

import argparse
import logging

from experiments.errors import ExperimentError
from pepper_sim.retarget.methods import DEFAULT_METHOD, METHODS


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `replay`."""
    p = subparsers.add_parser(
        "replay",
        help="execute a motion file on the simulated Pepper; write a video and a safety report",
        description="Retarget every sequence of MOTIONS.npz onto Pepper's arms, pass it through the safety layer "
        "(NaN rejected, positions clamped, velocities limited) and execute it in MuJoCo. Arm up/down comes "
        "from the file's arm_up flags, else from the class majority of --arm-up-from, else arms down.",
    )
    p.add_argument("motions", metavar="MOTIONS.npz", help="canonical motion file")
    p.add_argument("--video", default=None, metavar="OUT", help="write the executed actions as .mp4 or .gif")
    p.add_argument("--camera", default="front", choices=("front", "head"), help="video camera (default front)")
    p.add_argument("--width", type=int, default=640, help="video width in pixels (default 640)")
    p.add_argument("--height", type=int, default=480, help="video height in pixels (default 480)")
    p.add_argument("--video-fps", type=float, default=None, help="video frame rate (default: the motion's fps)")
    p.add_argument("--shadows", action="store_true", help="render shadows when the video holds several sequences too "
                   "(about twice the rendering time; a single sequence always has them)")
    p.add_argument("--report", default=None, metavar="OUT.json", help="write the per-action safety report")
    p.add_argument("--label", default=None, help="only the sequences with this label")
    p.add_argument("--split", default=None, choices=("train", "test"), help="only the sequences of this split")
    p.add_argument("--index", type=_indices, default=None, metavar="I[,J...]",
                   help="only these sequences, in this order (0-based, after --label and --split), e.g. 0,1,2")
    p.add_argument("--arm-up-from", default=None, metavar="TRAIN.npz",
                   help="motion file whose per-class arm_up majority is used where MOTIONS.npz has no flags")
    p.add_argument("--retarget", default=DEFAULT_METHOD, choices=METHODS,
                   help="3d: joints whose frontal-plane picture shows the planar angles; planar: arms in the frontal "
                   f"plane (ShoulderPitch +-90 deg) (default {DEFAULT_METHOD})")
    p.add_argument("--measured", default=None, metavar="OUT.npz",
                   help="write the measured motion (planar angles and arm-up flags read back from MuJoCo at the "
                   "frame times) as a motion file with the same labels, lengths, fps and split")
    p.set_defaults(func=_run)


def _indices(text: str) -> tuple[int, ...]:
    """argparse type for "I[,J...]": sequence indices separated by commas."""
    try:
        return tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected integers separated by commas, got {text!r}") from None


def _action_entry(index: int, label: str, result, picture_error) -> dict:
    import numpy as np

    from pepper_sim.robot.joints import ARM_JOINTS

    def per_joint(values) -> dict[str, float]:
        return {j: round(float(v), 4) for j, v in zip(ARM_JOINTS, values, strict=True)}

    return {"index": index, "label": label, **result.safety.to_dict(),
            "max_picture_error_deg": round(float(picture_error.max()), 4),
            "picture_rms_deg": round(float(np.sqrt((picture_error**2).mean())), 4),
            "tracking_rms_deg": per_joint(result.tracking_rms_deg),
            "tracking_max_deg": per_joint(result.tracking_max_deg)}


def picture_summary(errors: list) -> dict:
    """Median, p95 and max over all frames and columns of the commanded joints' picture error (degrees)."""
    import numpy as np

    flat = np.concatenate([e.ravel() for e in errors])
    return {"median": round(float(np.median(flat)), 4), "p95": round(float(np.percentile(flat, 95)), 4),
            "max": round(float(flat.max()), 4)}


def _run(args: argparse.Namespace) -> int:

    from experiments.run.progress import progress_bar
    from pepper_sim.files.atomic_io import write_json
    from pepper_sim.files.motion_file import read_motions, write_motions
    from pepper_sim.files.pose_angles import picture_error_pct, picture_summary_pct
    from pepper_sim.retarget.frontal import arm_up_from_majority, picture_error_deg
    from pepper_sim.sim.execute import execute_motions, measured_motions
    from pepper_sim.sim.render import check_video_path, write_replays_video
    from pepper_sim.sim.safety import summarize_reports
    from pepper_sim.sim.simulator import PepperSimulator

    if args.video:
        check_video_path(args.video)
    motions = read_motions(args.motions)
    if args.label is not None or args.split is not None:
        motions = motions.where(label=args.label, split=args.split)
    if args.index is not None:
        for i in args.index:
            if not 0 <= i < len(motions):
                raise ExperimentError(f"--index: {i} is not in 0..{len(motions) - 1} ({len(motions)} sequences)")
            if args.index.count(i) > 1:
                raise ExperimentError(f"--index: {i} is given twice")
        motions = motions.select(list(args.index))
    majority = arm_up_from_majority(read_motions(args.arm_up_from)) if args.arm_up_from else None
    if motions.arm_up is None and majority is None:
        logging.getLogger(__name__).warning(
            "%s: no arm_up flags and no --arm-up-from: %s", args.motions,
            "both arms down" if args.retarget == "planar" else "each arm shows its wrist where it fits best")
    sim = PepperSimulator()
    results = execute_motions(motions, sim, majority, args.retarget)  # every sequence checked before any runs
    errors = [picture_error_deg(motions.sequence(i), r.commanded_rad, motions.representation)
              for i, r in enumerate(results)]
    for i, result in enumerate(results):
        print(f"{i:4d} {motions.labels[i]:>10s}: safe={result.safety.safe!s:5s} rms max="
              f"{result.tracking_rms_deg.max():6.2f} deg, picture error max {errors[i].max():6.2f} deg, "
              f"self-collision frames={result.safety.self_collisions}")
    summary = summarize_reports([r.safety for r in results]) | {"picture_error_deg": picture_summary(errors)}
    if motions.representation == "frontal":  # what the robot showed against the file, per class
        shown = {c: [picture_error_pct(motions.sequence(i), r.frontal_deg[:int(motions.lengths[i])])
                     for i, r in enumerate(results) if motions.labels[i] == c] for c in motions.classes}
        summary["executed_picture"] = {c: picture_summary_pct(e) for c, e in shown.items()}
        for c, p in summary["executed_picture"].items():
            print(f"{c}: executed picture error median {p['median_pct']:.1f} % / p95 {p['p95_pct']:.1f} % of the "
                  f"arm's length, {100 * p['miss_share']:.0f} % of the frames off by more than 10 %")
    print(f"{len(results)} actions ({args.retarget} retargeting), safe fraction {summary['safe_fraction']:.3f}, "
          f"picture error of the commands median {summary['picture_error_deg']['median']:.2f} / p95 "
          f"{summary['picture_error_deg']['p95']:.2f} deg, measured range overshoot max "
          f"{max(summary['range_overshoot_deg'].values()):.2f} deg")
    if args.video:
        captions = [f"#{i} {motions.labels[i]}: {'safe' if r.safety.safe else 'NOT safe'}"
                    for i, r in enumerate(results)]
        with progress_bar(len(results), "sequences rendered") as done:
            write_replays_video(args.video, sim, results, captions, camera=args.camera, width=args.width,
                                height=args.height, fps=args.video_fps, done=done,
                                shadows=args.shadows or len(results) == 1)
        print(f"video: {args.video} ({len(results)} sequences, lead-ins left out)")
    if args.measured:
        write_motions(args.measured, measured_motions(motions, results, args.measured))
        print(f"measured motion: {args.measured}")
    if args.report:
        write_json(args.report, {
            "motions": str(args.motions),
            "fps": motions.fps,
            "retarget": args.retarget,
            "actions": [_action_entry(i, str(motions.labels[i]), r, errors[i]) for i, r in enumerate(results)],
            "summary": summary,
        })
        print(f"report: {args.report}")
    return 0
