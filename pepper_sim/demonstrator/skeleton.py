"""The demonstrator's body: a stick figure with flat-coloured joint markers, added to a MuJoCo spec.

Frame of the figure (body ``demo_human``): origin at the neck (midpoint of the shoulders), x toward
the camera, y the person's left (image right), z up. The arms move in planes parallel to the y-z
plane (planar motion, as in the paper): each shoulder and elbow is a hinge about x, so a joint's
angle is the planar angle itself. Each hand has a finger hinge about its own y axis that curls
the fingers behind the palm (a fist hides the fingertip marker).

The right arm's plane is slightly behind the left arm's and both are in front of the torso, so an
arm crossing the body or the other arm really occludes markers in the image.
"""

from __future__ import annotations

import mujoco
import numpy as np

SHOULDER_HALF_WIDTH = 0.19  # m, neck to shoulder
UPPER_ARM = 0.28  # m, shoulder to elbow
FOREARM = 0.25  # m, elbow to wrist
PALM = 0.05  # m, wrist to knuckles (palm marker)
FINGER = 0.10  # m, knuckles to fingertip marker
TORSO = 0.50  # m, neck to hips
HIP_HALF_WIDTH = 0.11  # m
ARM_DEPTH = {"R": 0.09, "L": 0.16}  # m in front of the torso axis: the left arm passes in front of the right
MARKER_RADIUS = 0.032  # m, shoulder/elbow/wrist/neck markers (about 5 px at 2 m in a 320x240 image)
MARKER_LIFT = 0.035  # m, arm markers sit this far in front of their joint so that their own limbs never cover them
HAND_MARKER_RADIUS = 0.024  # m, palm and fingertip markers
FIST_CURL = np.radians(120.0)  # finger hinge angle of a closed hand (fingertip hidden behind the palm)
SKIN = (0.80, 0.66, 0.52)  # body colour (never a marker colour)
FIGURE_GROUP = 1  # geom group of the figure (the robot's geoms use other groups)
CLOTHES = (0.30, 0.35, 0.45)

# Marker name -> (COCO-18 index or hand slot, RGB in 0..255). Every colour has a channel at 255 and
# channels only in {0, 128, 255}, far (>= 127 in some channel) from each other, the skin and the clothes.
MARKERS: dict[str, tuple[str, int, tuple[int, int, int]]] = {
    "nose": ("body", 0, (255, 0, 255)),
    "neck": ("body", 1, (255, 255, 0)),
    "r_shoulder": ("body", 2, (255, 0, 0)),
    "r_elbow": ("body", 3, (0, 255, 0)),
    "r_wrist": ("body", 4, (0, 0, 255)),
    "l_shoulder": ("body", 5, (255, 128, 0)),
    "l_elbow": ("body", 6, (0, 255, 255)),
    "l_wrist": ("body", 7, (128, 0, 255)),
    "r_hip": ("body", 8, (128, 255, 0)),
    "l_hip": ("body", 11, (0, 128, 255)),
    "r_palm": ("r_hand", 0, (255, 0, 128)),
    "r_tip": ("r_hand", 1, (128, 255, 255)),
    "l_palm": ("l_hand", 0, (0, 255, 128)),
    "l_tip": ("l_hand", 1, (255, 128, 255)),
}
# qpos names of the figure's joints, in the order of `pose_to_qpos`.
JOINTS = ("demo_r_shoulder", "demo_r_elbow", "demo_l_shoulder", "demo_l_elbow", "demo_r_fingers", "demo_l_fingers")


def _rgba(rgb: tuple[float, float, float]) -> list[float]:
    return [*rgb, 1.0]


def _marker(body: mujoco.MjsBody, name: str, pos: list[float], radius: float = MARKER_RADIUS) -> None:
    rgb = MARKERS[name][2]
    body.add_geom(name=f"demo_marker_{name}", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0], pos=pos,
                  rgba=[c / 255.0 for c in rgb] + [1.0], contype=0, conaffinity=0, group=FIGURE_GROUP)


def _moving_body(parent: mujoco.MjsBody, name: str, pos: list[float]) -> mujoco.MjsBody:
    """A child body with explicit inertia (the robot's compiler does not derive it from geoms)."""
    body = parent.add_body(name=name, pos=pos, mass=0.3, inertia=[1e-3, 1e-3, 1e-3])
    body.explicitinertial = True
    return body


def _capsule(body: mujoco.MjsBody, a: list[float], b: list[float], radius: float, rgb: tuple[float, ...]) -> None:
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[*a, *b], size=[radius, 0, 0], rgba=_rgba(rgb),
                  contype=0, conaffinity=0, group=FIGURE_GROUP)


def _arm(torso: mujoco.MjsBody, side: str) -> None:
    """Upper arm, forearm, hand and fingers of one side ("R": the person's right, at -y)."""
    s = -1.0 if side == "R" else 1.0
    axis = [s, 0.0, 0.0]  # positive angle = abduction (outward), elbow fold toward the head side
    x = ARM_DEPTH[side]
    p = side.lower()
    upper = _moving_body(torso, f"demo_{p}_upper_arm", [x, s * SHOULDER_HALF_WIDTH, 0.0])
    upper.add_joint(name=f"demo_{p}_shoulder", type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis)
    _capsule(upper, [0, 0, 0], [0, 0, -UPPER_ARM], 0.028, SKIN)
    _marker(upper, f"{p}_shoulder", [MARKER_LIFT, 0, 0])
    fore = _moving_body(upper, f"demo_{p}_forearm", [0, 0, -UPPER_ARM])
    fore.add_joint(name=f"demo_{p}_elbow", type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis)
    _capsule(fore, [0, 0, 0], [0, 0, -FOREARM], 0.024, SKIN)
    _marker(fore, f"{p}_elbow", [MARKER_LIFT, 0, 0])
    hand = fore.add_body(name=f"demo_{p}_hand", pos=[0, 0, -FOREARM])  # welded to the forearm
    _marker(hand, f"{p}_wrist", [MARKER_LIFT, 0, 0])
    hand.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.012, 0.035, PALM / 2 + 0.01], pos=[-0.015, 0, -PALM / 2],
                  rgba=_rgba(SKIN), contype=0, conaffinity=0, group=FIGURE_GROUP)
    _marker(hand, f"{p}_palm", [0, 0, -PALM], HAND_MARKER_RADIUS)
    fingers = _moving_body(hand, f"demo_{p}_fingers_body", [-0.015, 0, -PALM])
    fingers.add_joint(name=f"demo_{p}_fingers", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
    _capsule(fingers, [0, 0, 0], [0, 0, -FINGER + 0.02], 0.012, SKIN)
    _marker(fingers, f"{p}_tip", [0.015, 0, -FINGER], HAND_MARKER_RADIUS)


def add_human(world: mujoco.MjsBody, pos: np.ndarray, quat: np.ndarray, floor_z: float = 0.0) -> None:
    """Add the figure under ``world`` with its neck at ``pos`` (world) and orientation ``quat`` (w, x, y, z).

    The legs reach down to ``floor_z`` (assumes the figure is about upright).
    """
    torso = world.add_body(name="demo_human", pos=list(map(float, pos)), quat=list(map(float, quat)))
    torso.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.15, TORSO / 2], pos=[0, 0, -TORSO / 2],
                   rgba=_rgba(CLOTHES), contype=0, conaffinity=0, group=FIGURE_GROUP)
    _capsule(torso, [0, -SHOULDER_HALF_WIDTH, 0], [0, SHOULDER_HALF_WIDTH, 0], 0.04, CLOTHES)
    _capsule(torso, [0, 0, 0], [0, 0, 0.12], 0.035, SKIN)
    torso.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.1, 0, 0], pos=[0, 0, 0.23], rgba=_rgba(SKIN),
                   contype=0, conaffinity=0, group=FIGURE_GROUP)
    _marker(torso, "neck", [0.06, 0, 0])
    _marker(torso, "nose", [0.1, 0, 0.22], HAND_MARKER_RADIUS)
    leg = max(float(pos[2]) - TORSO - floor_z, 0.1)
    for s, name in ((-1.0, "r_hip"), (1.0, "l_hip")):
        _capsule(torso, [0, s * HIP_HALF_WIDTH, -TORSO], [0, s * HIP_HALF_WIDTH, -TORSO - leg], 0.05, CLOTHES)
        _marker(torso, name, [0.06, s * HIP_HALF_WIDTH, -TORSO])
    _arm(torso, "R")
    _arm(torso, "L")


def pose_to_qpos(hinge_deg: np.ndarray, hand_open: np.ndarray) -> np.ndarray:
    """(T, 4) hinge angles (R shoulder, R elbow, L shoulder, L elbow of the person, degrees) and (T, 2) bool
    hand open (the person's right, left = the robot-side L, R columns) -> (T, 6) qpos of JOINTS (radians)."""
    hinge = np.radians(np.asarray(hinge_deg, dtype=np.float64))
    curl = np.where(np.asarray(hand_open, dtype=bool), 0.0, FIST_CURL)
    return np.concatenate([hinge, curl], axis=1)


def planar_keypoints(hinge_deg: np.ndarray) -> np.ndarray:
    """Exact COCO-18 keypoints (T, 18, 3) of the arms in the figure's frontal plane (metres, y down, confidence 1
    for the neck, shoulders, elbows and wrists): the ground truth the image detections are compared with."""
    h = np.radians(np.asarray(hinge_deg, dtype=np.float64))
    t = len(h)
    kp = np.zeros((t, 18, 3))
    for (sh, el), side, first in (((0, 1), -1.0, 2), ((2, 3), 1.0, 5)):
        shoulder = np.array([side * SHOULDER_HALF_WIDTH, 0.0])
        up = h[:, sh]
        fore = h[:, sh] + h[:, el]
        elbow = shoulder + UPPER_ARM * np.stack([side * np.sin(up), np.cos(up)], axis=1)  # (x right, y down)
        wrist = elbow + FOREARM * np.stack([side * np.sin(fore), np.cos(fore)], axis=1)
        kp[:, first, :2], kp[:, first + 1, :2], kp[:, first + 2, :2] = shoulder, elbow, wrist
        kp[:, first:first + 3, 2] = 1.0
    kp[:, 1, 2] = 1.0  # the neck is the origin
    return kp
