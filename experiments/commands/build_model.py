"""`pepper-imitate build-model`: regenerate the MJCF of Pepper's arms from the URDF."""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `build-model`."""
    p = subparsers.add_parser(
        "build-model",
        help="convert a URDF into a MuJoCo MJCF (default: models/pepper_arms.urdf -> models/pepper_arms.xml)",
        description="Convert a URDF into Menagerie-style MJCF: one <position> servo per kept joint, default "
        "classes, home keyframe, shoulder/elbow/wrist sites and the CameraTop camera. Joints not kept are "
        "frozen at 0. Missing mesh files are replaced by primitive shapes, with a warning.",
    )
    p.add_argument("--urdf", default=None, metavar="P", help="input URDF (default models/pepper_arms.urdf)")
    p.add_argument("--out", default=None, metavar="P", help="output MJCF (default models/pepper_arms.xml)")
    p.add_argument("--joints", nargs="+", default=None, metavar="NAME",
                   help="joints kept movable (default: every movable, non-mimic joint); the others are frozen")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import mujoco

    from pepper_sim.files.atomic_io import write_text
    from pepper_sim.robot.joints import robot_path, urdf_path
    from pepper_sim.robot.urdf_to_mjcf import convert_urdf

    out = args.out or robot_path()
    xml = convert_urdf(args.urdf or urdf_path(), joints=args.joints)
    write_text(out, xml)
    model = mujoco.MjModel.from_xml_string(xml)
    print(f"{out}: {model.nbody - 1} bodies, {model.njnt} joints, {model.nu} position actuators, "
          f"{model.ngeom} geoms")
    return 0
