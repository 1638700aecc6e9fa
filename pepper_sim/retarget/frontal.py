"""Retargeting: the dataset's 4 planar angles <-> Pepper's 10 arm joints.

Two methods, selected by ``method`` (``METHODS``):

- ``"3d"`` (the default, `pepper_sim.retarget.solve3d`, derived in its docstring): per frame
  ShoulderPitch, ShoulderRoll, ElbowYaw and ElbowRoll whose projection on the frontal plane shows
  the 4 planar angles and the arm-up flags. Each picture has a 2-parameter family of solutions (the
  upper arm and the forearm lean towards the viewer by phi and chi); each member is closed form.
  A Viterbi pass over a grid of leans picks one continuous member per frame inside the joint ranges
  less the safety margin, within the velocity limits and clear of the body and the other arm.
  Leaning shows what the frontal plane cannot: bends past ElbowRoll's 89.5 deg, and the forearm up
  with the elbow below the shoulder. Pictures no configuration can show get the nearest one; the
  solution says how far off (``retarget`` returns a ``Solution`` with the picture error per frame).
- ``"planar"``: the closed form below, arms in the frontal plane; kept to compare.

**Frames.** The robot faces +x, +y is its left, +z up; the frontal plane is the y-z plane and
"seen from the front" means projected onto it (drop x). The dataset mirrors the person: the
robot-left columns use the person's right arm, so the robot shows what a mirror would.

**Planar forward map (planar -> joints), derived from the URDF's kinematics.** Put the shoulder
pitch at +pi/2 (arm down) or -pi/2 (arm up). ShoulderPitch turns about y, so either way the bicep
frame's z axis (the ShoulderRoll axis) becomes world +-x: ShoulderRoll then turns the upper arm
*inside* the frontal plane, and with ElbowYaw = 0 the ElbowRoll axis is that same axis tilted by
the elbow frame's fixed pitch of -0.157 rad. Everything is planar except that tilt, which gives
two exact, closed-form corrections:

- the elbow sits 0.015 m beside the upper-arm axis (origin 0.1812, +-0.015, 0.00013), so the
  projected upper arm is ``DELTA = atan2(0.015, 0.1812)`` = 4.73 deg further outward than the
  ShoulderRoll angle: ``ShoulderRoll = s * (shoulder - DELTA)``;
- the forearm (0.15 m along x of the tilted frame) projects to the in-plane angle
  ``gamma = atan2(sin(e), cos(TILT) * cos(e))`` from the bicep axis, and the measured bend is
  ``gamma - DELTA``; so ``ElbowRoll = -s * atan2(cos(TILT) * sin(bend - DELTA), cos(bend - DELTA))``.

Here s = +1 for the left arm, -1 for the right (mirror symmetry), shoulder = s * column (deg,
positive outward) and bend = -s * elbow column (positive bent). ElbowYaw and WristYaw stay 0.

**Up or down (planar).** ElbowRoll bends one way only: with the arm down the forearm folds towards the body
and the wrist stays below the elbow; with the arm up (pitch -pi/2) it folds towards the head and
the wrist stays above. So the data's arm-direction flag (wrist above elbow) picks the pitch sign
frame by frame. Without flags, ``arm_up_from_majority`` gives each class's per-arm majority over its
training frames. The planar angles are unsigned image angles, so both choices show the same 2D
angles; a person's "upper arm below horizontal, forearm up" comes out as the mirror pose above it.

**Inverse (joints -> planar).** Forward kinematics in MuJoCo, the shoulder, elbow and wrist sites
projected onto the frontal plane, the neck taken as the midpoint of the shoulders (OpenPose's
neck keypoint lies between the shoulders), then the dataset README's formulas
(``pepper_sim.files.pose_angles.arm_columns``, the core of ``keypoints_to_columns``).

**The frontal representation** (``representation="frontal"``, `pepper_sim.files.pose_angles`): full-circle
shoulders and signed elbows name the picture, so the 3D method takes them without flags (one 2D arm per frame,
`pepper_sim.retarget.solve3d`) and the inverse reads them back with ``frontal_columns``; the planar method
takes their dataset columns and wrist-above-elbow flags (``frontal_to_dataset``, ``wrist_above_elbow``).

**What the planar method can show.** Because of the 15 mm elbow offset an arm never looks perfectly
straight or perfectly vertical: ``planar_range_deg()`` gives the box of planar angles whose
joints lie inside the limits (its figures: ``pepper_sim/README.md``, Retargeting). Inside it the
round trip planar -> joints -> FK -> planar is exact; outside it the safety layer clamps the joints
and reports it.
"""

from __future__ import annotations

from functools import lru_cache

import mujoco
import numpy as np

from pepper_sim.errors import PepperSimError
from pepper_sim.files.motion_file import FPS, MotionFileError, Motions
from pepper_sim.files.pose_angles import (
    DEFAULT_REPRESENTATION,
    REPRESENTATIONS,
    arm_columns,
    frontal_columns,
    frontal_to_dataset,
    wrist_above_elbow,
)
from pepper_sim.retarget.methods import DEFAULT_METHOD, METHODS
from pepper_sim.retarget.solve3d import (
    Solution,
    arm_geometry,
    arm_picture,
    arm_picture_frontal,
    left_frame,
    retarget_3d,
)
from pepper_sim.robot.joints import ARM_JOINTS, SITES, robot_path

DELTA = float(np.arctan2(0.015, 0.1812))  # rad: projected offset of the elbow beside the upper-arm axis
TILT = 0.157079  # rad: fixed pitch of the elbow frame (origin rpy 0 -0.157079 0)
PITCH_DOWN, PITCH_UP = np.pi / 2, -np.pi / 2
_ARMS = (("L", 1.0), ("R", -1.0))  # side, mirror sign s
_INDEX = {name: i for i, name in enumerate(ARM_JOINTS)}


def _check_planar(planar_deg: np.ndarray) -> np.ndarray:
    planar = np.asarray(planar_deg, dtype=np.float64)
    if planar.ndim != 2 or planar.shape[1] != 4 or planar.shape[0] == 0:
        raise PepperSimError(f"field 'planar_deg': shape must be (T, 4) with T >= 1, got {planar.shape}")
    if not np.isfinite(planar).all():
        frame = int(np.argwhere(~np.isfinite(planar))[0, 0])
        raise PepperSimError(f"field 'planar_deg': non-finite value at frame {frame}: {planar[frame].tolist()}")
    return planar


def _check_arm_up(arm_up: np.ndarray | None, frames: int) -> np.ndarray:
    if arm_up is None:
        return np.zeros((frames, 2), dtype=bool)
    flags = np.asarray(arm_up)
    if flags.dtype != bool:
        raise PepperSimError(f"field 'arm_up': dtype must be bool, got {flags.dtype}")
    if flags.shape == (2,):
        return np.broadcast_to(flags, (frames, 2))
    if flags.shape != (frames, 2):
        raise PepperSimError(f"field 'arm_up': shape must be (2,) or ({frames}, 2), got {flags.shape}")
    return flags


def _elbow_roll_magnitude(bend: np.ndarray) -> np.ndarray:
    """|ElbowRoll| (rad) that makes the projected bend equal ``bend`` (rad)."""
    return np.arctan2(np.cos(TILT) * np.sin(bend - DELTA), np.cos(bend - DELTA))


def check_method(method: str) -> str:
    """``method`` if it is one of ``METHODS``; PepperSimError naming the field otherwise."""
    if method not in METHODS:
        raise PepperSimError(f"field 'retarget': {method!r} is not one of {list(METHODS)}")
    return method


def check_representation(representation: str) -> str:
    """``representation`` if it is one of ``REPRESENTATIONS``; PepperSimError naming the field otherwise."""
    if representation not in REPRESENTATIONS:
        raise PepperSimError(f"field 'representation': {representation!r} is not one of {list(REPRESENTATIONS)}")
    return representation


def retarget(planar_deg: np.ndarray, arm_up: np.ndarray | None = None, fps: float = FPS,
             representation: str = DEFAULT_REPRESENTATION) -> Solution:
    """The 3D method with its diagnostics: (T, 4) planar degrees, flags (T, 2) or (2,) bool (None: free) ->
    ``Solution`` (joints, picture error, frames out of reach or shortened to the velocity limits).
    Frontal angles name the picture: their flags are not used."""
    frontal = check_representation(representation) == "frontal"
    planar = _check_planar(planar_deg)
    if not (isinstance(fps, int | float) and np.isfinite(fps) and fps > 0):
        raise PepperSimError(f"field 'fps': must be a positive number, got {fps!r}")
    flags = None if arm_up is None or frontal else _check_arm_up(arm_up, planar.shape[0])
    return retarget_3d(planar, flags, float(fps), frontal)


def planar_to_joints(planar_deg: np.ndarray, arm_up: np.ndarray | None = None, method: str = DEFAULT_METHOD,
                     fps: float = FPS, representation: str = DEFAULT_REPRESENTATION) -> np.ndarray:
    """(T, 4) planar degrees and (T, 2) or (2,) bool arm-up flags -> (T, 10) rad, by ``method``.

    ``"3d"``: inside the joint ranges less the safety margin, steps within the velocity limits at
    ``fps``; flags None leave each arm free to show its wrist above or below the elbow.
    ``"planar"``: flags None mean both arms down; the joints are not clamped: out-of-reach angles give
    out-of-range joints, which the safety layer clamps and counts. ``representation``: what the angles are
    (module docstring); frontal angles need no flags.
    """
    if check_method(method) == "3d":
        return retarget(planar_deg, arm_up, fps, representation).joints
    if check_representation(representation) == "frontal":
        frontal = _check_planar(planar_deg)
        planar_deg, arm_up = frontal_to_dataset(frontal), wrist_above_elbow(frontal)
    planar = np.radians(_check_planar(planar_deg))
    flags = _check_arm_up(arm_up, planar.shape[0])
    out = np.zeros((planar.shape[0], len(ARM_JOINTS)))
    for k, (side, s) in enumerate(_ARMS):
        shoulder = s * planar[:, 2 * k]
        bend = -s * planar[:, 2 * k + 1]
        out[:, _INDEX[f"{side}ShoulderPitch"]] = np.where(flags[:, k], PITCH_UP, PITCH_DOWN)
        out[:, _INDEX[f"{side}ShoulderRoll"]] = s * (shoulder - DELTA)
        out[:, _INDEX[f"{side}ElbowRoll"]] = -s * _elbow_roll_magnitude(bend)
    return out


def picture_deg(joints_rad: np.ndarray, representation: str = DEFAULT_REPRESENTATION) -> tuple[np.ndarray, np.ndarray]:
    """(T, 10) arm joints -> (T, 4) planar degrees (of ``representation``) and (T, 2) wrist-above-elbow flags the
    camera sees.

    Closed-form forward kinematics, the same numbers as ``joints_to_columns`` (MuJoCo) without a model pass.
    """
    q = np.asarray(joints_rad, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != len(ARM_JOINTS):
        raise PepperSimError(f"field 'joints_rad': shape must be (T, {len(ARM_JOINTS)}), got {q.shape}")
    arms = left_frame(q)  # the right arm as the left one's mirror image
    picture = arm_picture_frontal if check_representation(representation) == "frontal" else arm_picture
    shoulder, bend, up = picture(arms, arm_geometry())
    planar = np.column_stack([shoulder[0], -bend[0], -shoulder[1], bend[1]])
    return planar, up.T


def picture_error_deg(planar_deg: np.ndarray, joints_rad: np.ndarray,
                      representation: str = DEFAULT_REPRESENTATION) -> np.ndarray:
    """(T, 4) |requested planar degrees - the picture of the (T, 10) joints| (frontal: the short way round)."""
    diff = picture_deg(joints_rad, representation)[0] - _check_planar(planar_deg)
    return np.abs(diff) if representation == "dataset" else np.abs(180.0 - np.mod(180.0 - diff, 360.0))


def planar_range_deg(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """(4, 2) [low, high] planar degrees per column whose retargeted joints lie in [lower, upper] (rad, (10,)).

    Shoulders stop at 90 deg: beyond horizontal the unsigned image angle folds back.
    """
    box = np.zeros((4, 2))
    c = np.cos(TILT)
    for k, (side, s) in enumerate(_ARMS):
        i, j = _INDEX[f"{side}ShoulderRoll"], _INDEX[f"{side}ElbowRoll"]
        roll = np.sort([s * lower[i], s * upper[i]])  # outward magnitudes
        elbow = np.sort([-s * lower[j], -s * upper[j]])
        shoulder = np.array([roll[0] + DELTA, min(roll[1] + DELTA, np.pi / 2)])
        bend = DELTA + np.arctan2(np.sin(elbow), c * np.cos(elbow))  # inverse of _elbow_roll_magnitude
        box[2 * k] = np.sort(s * np.degrees(shoulder))
        box[2 * k + 1] = np.sort(-s * np.degrees(bend))
    return box


def sites_to_planar(sites: np.ndarray, representation: str = DEFAULT_REPRESENTATION) -> np.ndarray:
    """(T, 6, 3) world positions of L shoulder, elbow, wrist, R shoulder, elbow, wrist -> (T, 8) columns.

    Columns as in the dataset, or the frontal ones (4 degrees, arm direction 0/100, hand columns 0).
    """
    sites = np.asarray(sites, dtype=np.float64)
    if sites.ndim != 3 or sites.shape[1:] != (6, 3):
        raise PepperSimError(f"field 'sites': shape must be (T, 6, 3), got {sites.shape}")
    if not np.isfinite(sites).all():
        raise PepperSimError("field 'sites': non-finite position")
    # Frontal-plane image: x = world y, y = -world z (image y grows downwards). Points 2-4 are the robot-left arm,
    # which plays the person's right (mirror), 5-7 the right arm.
    points = np.zeros((sites.shape[0], 8, 2))  # index 0 (nose) is unused
    points[:, 2:, 0] = sites[..., 1]
    np.negative(sites[..., 2], out=points[:, 2:, 1])
    points[:, 1] = 0.5 * (points[:, 2] + points[:, 5])  # neck between the shoulders
    if check_representation(representation) == "dataset":
        return arm_columns(points)
    points[..., 0] *= -1.0  # seen as the person it mirrors: the robot's left arm is the image's left (outward -x)
    return frontal_columns(points)


@lru_cache(maxsize=1)
def _default_model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(robot_path()))


def site_ids(model: mujoco.MjModel) -> np.ndarray:
    """Site ids of the 6 arm sites, in ``sites_to_planar`` order."""
    names = [*SITES["L"], *SITES["R"]]
    return np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, n) for n in names])


def joint_qpos_addresses(model: mujoco.MjModel, joints: tuple[str, ...] = ARM_JOINTS) -> np.ndarray:
    """qpos addresses of the named hinge joints; raises ValueError naming a joint the model lacks."""
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in joints]
    missing = [n for n, i in zip(joints, ids, strict=True) if i < 0]
    if missing:
        raise PepperSimError(f"model: joint {missing[0]!r} not found")
    return model.jnt_qposadr[ids]


def qpos_to_columns(model: mujoco.MjModel, qpos: np.ndarray, data: mujoco.MjData | None = None) -> np.ndarray:
    """(T, nq) full positions -> (T, 8) measured dataset columns, via forward kinematics of the arm sites.

    The first 4 columns are the planar degrees, 4-5 the arm directions (100 = wrist above elbow).
    """
    data = mujoco.MjData(model) if data is None else data
    sid = site_ids(model)
    sites = np.empty((len(qpos), 6, 3))
    for t, row in enumerate(qpos):
        data.qpos[:] = row
        mujoco.mj_kinematics(model, data)
        sites[t] = data.site_xpos[sid]
    return sites_to_planar(sites)


def joints_to_columns(joints_rad: np.ndarray, model: mujoco.MjModel | None = None) -> np.ndarray:
    """(T, 10) arm joints (rad) -> (T, 8) measured columns (other joints at the model's qpos0)."""
    q = np.asarray(joints_rad, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != len(ARM_JOINTS):
        raise PepperSimError(f"field 'joints_rad': shape must be (T, {len(ARM_JOINTS)}), got {q.shape}")
    model = _default_model() if model is None else model
    qpos = np.repeat(model.qpos0[None], len(q), axis=0)
    qpos[:, joint_qpos_addresses(model)] = q
    return qpos_to_columns(model, qpos)


def joints_to_planar(joints_rad: np.ndarray, model: mujoco.MjModel | None = None) -> np.ndarray:
    """(T, 10) arm joints (rad) -> (T, 4) planar degrees the robot shows (the inverse of ``planar_to_joints``)."""
    return joints_to_columns(joints_rad, model)[:, :4]


def arm_up_from_majority(motions: Motions) -> dict[str, np.ndarray]:
    """Each class's (2,) bool (left, right): True where most of its valid frames have the wrist above the elbow.

    Pass the training motions; classes come in order of first appearance.
    """
    if motions.arm_up is None:
        raise MotionFileError(f"{motions.source}: field 'arm_up' is absent, cannot take the class majority")
    valid = np.arange(motions.angles_deg.shape[1])[None, :] < motions.lengths[:, None]
    out = {}
    for label in motions.classes:
        rows = motions.labels == label
        flags = motions.arm_up[rows][valid[rows]]  # (frames, 2)
        out[label] = flags.mean(axis=0) > 0.5
    return out
