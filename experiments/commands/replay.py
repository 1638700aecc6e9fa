"""`pepper-imitate replay`: retarget, filter and execute a motion file in MuJoCo; write a video and a report."""

from __future__ import annotations

import argparse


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
    p.add_argument("--report", default=None, metavar="OUT.json", help="write the per-action safety report")
    p.add_argument("--label", default=None, help="only the sequences with this label")
    p.add_argument("--split", default=None, choices=("train", "test"), help="only the sequences of this split")
    p.add_argument("--arm-up-from", default=None, metavar="TRAIN.npz",
                   help="motion file whose per-class arm_up majority is used where MOTIONS.npz has no flags")
    p.set_defaults(func=_run)


def _action_entry(index: int, label: str, result) -> dict:
    from pepper_sim.joints import ARM_JOINTS

    def per_joint(values) -> dict[str, float]:
        return {j: round(float(v), 4) for j, v in zip(ARM_JOINTS, values, strict=True)}

    return {"index": index, "label": label, **result.safety.to_dict(),
            "tracking_rms_deg": per_joint(result.tracking_rms_deg),
            "tracking_max_deg": per_joint(result.tracking_max_deg)}


def _run(args: argparse.Namespace) -> int:
    import numpy as np

    from pepper_sim.atomic_io import write_json
    from pepper_sim.execute import execute_motions
    from pepper_sim.motion_file import read_motions
    from pepper_sim.render import check_video_path, render_replay, write_video
    from pepper_sim.retarget import arm_up_from_majority
    from pepper_sim.safety import summarize_reports
    from pepper_sim.simulator import PepperSimulator

    if args.video:
        check_video_path(args.video)
    motions = read_motions(args.motions)
    if args.label is not None or args.split is not None:
        motions = motions.where(label=args.label, split=args.split)
    majority = arm_up_from_majority(read_motions(args.arm_up_from)) if args.arm_up_from else None
    if motions.arm_up is None and majority is None:
        print(f"{args.motions}: no arm_up flags and no --arm-up-from: both arms down")
    sim = PepperSimulator()
    frames: list[np.ndarray] = []
    results = []
    for i, result in enumerate(execute_motions(motions, sim=sim, arm_up=majority)):
        results.append(result)
        if args.video:
            frames += render_replay(sim, result, camera=args.camera, width=args.width, height=args.height,
                                    fps=args.video_fps)
        print(f"{i:4d} {motions.labels[i]:>10s}: safe={result.safety.safe!s:5s} rms max="
              f"{result.tracking_rms_deg.max():6.2f} deg, self-collision frames={result.safety.self_collisions}")
    summary = summarize_reports([r.safety for r in results])
    print(f"{len(results)} actions, safe fraction {summary['safe_fraction']:.3f}")
    if args.video:
        write_video(args.video, frames, args.video_fps or motions.fps)
        print(f"video: {args.video} ({len(frames)} frames)")
    if args.report:
        write_json(args.report, {
            "motions": str(args.motions),
            "fps": motions.fps,
            "actions": [_action_entry(i, str(motions.labels[i]), r) for i, r in enumerate(results)],
            "summary": summary,
        })
        print(f"report: {args.report}")
    return 0
