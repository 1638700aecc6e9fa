"""Pepper's joint names, limits, home posture, site names and model paths (the model's contract).

Joint vectors across the project are radians over `ARM_JOINTS`, in that order. The limits are read
from our URDF (`models/pepper_arms.urdf`), the single source of the official values; velocity limits,
which MJCF has no attribute for, are also stored in the generated MJCF as custom numerics
``velocity_limit_<joint>`` (see `model_velocity_limits`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pepper_sim.files.shared_data import MODELS_DIR

if TYPE_CHECKING:
    import mujoco

ARM_JOINTS: tuple[str, ...] = (
    "LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll", "LWristYaw",
    "RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw",
)
HEAD_JOINTS: tuple[str, ...] = ("HeadYaw", "HeadPitch")
# The hands (left, right): NAOqi's open fraction, 0.02 closed .. 0.98 open; in our model the fingers' angle (rad).
HAND_JOINTS: tuple[str, ...] = ("LHand", "RHand")
HAND_OPEN, HAND_CLOSED = 0.98, 0.02  # the targets of an open and a closed hand (the safety layer keeps its margin)


# The model's movable joints in its order (the URDF's tree: each arm with its hand, then the head).
MODEL_JOINTS: tuple[str, ...] = (*ARM_JOINTS[:5], HAND_JOINTS[0], *ARM_JOINTS[5:], HAND_JOINTS[1], *HEAD_JOINTS)


def hand_targets(hand_open: np.ndarray) -> np.ndarray:
    """(T, 2) bool hands open (left, right) -> (T, 2) targets of `HAND_JOINTS`."""
    return np.where(np.asarray(hand_open, dtype=bool), HAND_OPEN, HAND_CLOSED)

# Arms hanging along the body: ShoulderPitch 90 deg points the upper arm down, the rolls open the arms
# 5.7 deg away from the torso and bend the elbows 5.7 deg in the frontal plane (ElbowYaw 0, as the
# retargeting of a resting arm). Values have at most 6 significant digits, as written in the MJCF keyframe.
HOME: dict[str, float] = {
    "LShoulderPitch": 1.5708, "LShoulderRoll": 0.1, "LElbowYaw": 0.0, "LElbowRoll": -0.1, "LWristYaw": 0.0,
    "RShoulderPitch": 1.5708, "RShoulderRoll": -0.1, "RElbowYaw": 0.0, "RElbowRoll": 0.1, "RWristYaw": 0.0,
    "HeadYaw": 0.0, "HeadPitch": 0.0, "LHand": 0.5, "RHand": 0.5,  # the hands half open
}

# Site names at the shoulder, elbow and wrist joint centres of each arm, and the links they sit on.
SITES: dict[str, tuple[str, str, str]] = {
    "L": ("LShoulder_site", "LElbow_site", "LWrist_site"),
    "R": ("RShoulder_site", "RElbow_site", "RWrist_site"),
}
SITE_LINKS: dict[str, str] = {
    "LShoulder_site": "LShoulder", "LElbow_site": "LElbow", "LWrist_site": "l_wrist",
    "RShoulder_site": "RShoulder", "RElbow_site": "RElbow", "RWrist_site": "r_wrist",
}
# Pepper's forehead camera: the link carrying it (ours; SoftBank's URDF calls it CameraTop_frame).
CAMERA_LINKS: dict[str, str] = {"CameraTop": "CameraTop", "CameraTop_frame": "CameraTop"}
VELOCITY_NUMERIC = "velocity_limit_"
# rad the safety layer keeps clear of each position limit by clamping (about 0.11 deg); the 3D retargeting plans
# twice as far inside, so nothing it sends is clamped.
SAFETY_MARGIN_RAD = 0.002


def urdf_path() -> Path:
    """Our Pepper URDF, the source the MJCF is generated from."""
    return MODELS_DIR / "pepper_arms.urdf"


def robot_path() -> Path:
    """The generated MJCF of the robot alone (`pepper-imitate build-model` writes it)."""
    return MODELS_DIR / "pepper_arms.xml"


def scene_path() -> Path:
    """The scene: floor, light, cameras and the robot (includes `robot_path()`)."""
    return MODELS_DIR / "scene.xml"


@dataclass(frozen=True)
class JointLimit:
    """One joint's URDF limits."""

    lower: float  # rad (revolute) or m (prismatic)
    upper: float  # rad or m
    velocity: float  # rad/s or m/s
    effort: float  # N m or N


def read_urdf_limits(path: str | Path | None = None) -> dict[str, JointLimit]:
    """The `<limit>` of every joint that has one, parsed from a URDF (stdlib XML, no meshes loaded)."""
    path = Path(path) if path is not None else urdf_path()
    out: dict[str, JointLimit] = {}
    for joint in ET.parse(path).getroot().iter("joint"):
        limit = joint.find("limit")
        if limit is None or joint.get("type") == "fixed":
            continue
        out[joint.get("name", "")] = JointLimit(
            lower=float(limit.get("lower", "0")),
            upper=float(limit.get("upper", "0")),
            velocity=float(limit.get("velocity", "0")),
            effort=float(limit.get("effort", "0")),
        )
    return out


LIMITS: dict[str, JointLimit] = read_urdf_limits()


def limit_arrays(names: tuple[str, ...] = ARM_JOINTS) -> dict[str, np.ndarray]:
    """``{"lower", "upper", "velocity", "effort"}`` float64 arrays over ``names`` (default `ARM_JOINTS`)."""
    rows = [LIMITS[n] for n in names]
    return {f: np.array([getattr(r, f) for r in rows], dtype=np.float64)
            for f in ("lower", "upper", "velocity", "effort")}


def home_vector(names: tuple[str, ...] = ARM_JOINTS) -> np.ndarray:
    """`HOME` as a float64 vector over ``names``."""
    return np.array([HOME[n] for n in names], dtype=np.float64)


def model_velocity_limits(model: mujoco.MjModel, names: tuple[str, ...] = ARM_JOINTS) -> np.ndarray:
    """Velocity limits (rad/s) stored in a compiled MuJoCo model's ``velocity_limit_<joint>`` numerics."""
    return np.array([float(model.numeric(VELOCITY_NUMERIC + n).data[0]) for n in names], dtype=np.float64)
