"""Retargeting planar angles <-> Pepper's joints, checked against MuJoCo's forward kinematics."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pepper_sim.errors import PepperSimError
from pepper_sim.files.importers import load_icdl2022
from pepper_sim.files.motion_file import MotionFileError, Motions
from pepper_sim.retarget.frontal import (
    PITCH_DOWN,
    PITCH_UP,
    arm_up_from_majority,
    joints_to_columns,
    joints_to_planar,
    planar_range_deg,
    planar_to_joints,
)
from pepper_sim.robot.joints import ARM_JOINTS
from pepper_sim.sim.safety import SafetyLimits

LIMITS = SafetyLimits.from_urdf()
BOX = planar_range_deg(LIMITS.low, LIMITS.high)
IDX = {n: i for i, n in enumerate(ARM_JOINTS)}


@st.composite
def in_limit_planar(draw: st.DrawFn, frames: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """(frames, 4) planar degrees inside the reachable box and (frames, 2) arm-up flags."""
    unit = draw(arrays(np.float64, (frames, 4), elements=st.floats(0.0, 1.0)))
    planar = BOX[:, 0] + unit * (BOX[:, 1] - BOX[:, 0])
    flags = draw(arrays(np.bool_, (frames, 2)))
    return planar, flags


@settings(max_examples=40, deadline=None)
@given(in_limit_planar())
def test_round_trip_through_forward_kinematics_within_one_degree(sample: tuple[np.ndarray, np.ndarray]) -> None:
    planar, flags = sample
    joints = planar_to_joints(planar, flags, method="planar")
    assert np.all(joints >= LIMITS.low - 1e-9) and np.all(joints <= LIMITS.high + 1e-9)
    measured = joints_to_columns(joints)
    np.testing.assert_allclose(measured[:, :4], planar, atol=1.0)
    # the arm-direction flag is honoured: wrist above the elbow exactly when asked
    np.testing.assert_array_equal(measured[:, 4:6] > 50, flags)


def test_round_trip_is_exact_not_just_within_tolerance() -> None:
    rng = np.random.default_rng(0)
    planar = BOX[:, 0] + rng.random((200, 4)) * (BOX[:, 1] - BOX[:, 0])
    flags = rng.random((200, 2)) > 0.5
    measured = joints_to_planar(planar_to_joints(planar, flags, method="planar"))
    assert np.abs(measured - planar).max() < 1e-6


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 3), st.floats(0.5, 40.0), st.booleans())
def test_angles_beyond_the_box_need_joints_beyond_the_limits(column: int, beyond: float, low_side: bool) -> None:
    planar = BOX.mean(axis=1)[None].copy()
    planar[0, column] = BOX[column, 0] - beyond if low_side else BOX[column, 1] + beyond
    joints = planar_to_joints(planar, np.array([False, True]), method="planar")
    # a shoulder's outer bound is the image angle's 90 deg fold; past it the roll leaves its range
    # only once the 4.7 deg elbow offset is used up
    outer_shoulder = (column == 0 and not low_side) or (column == 2 and low_side)
    if not outer_shoulder or beyond > 4.3:
        assert np.any(joints < LIMITS.low) or np.any(joints > LIMITS.high)


def test_pitch_follows_the_arm_up_flags_and_yaws_stay_zero() -> None:
    planar = np.tile(BOX.mean(axis=1), (3, 1))
    flags = np.array([[True, False], [False, True], [True, True]])
    q = planar_to_joints(planar, flags, method="planar")
    np.testing.assert_array_equal(q[:, IDX["LShoulderPitch"]], [PITCH_UP, PITCH_DOWN, PITCH_UP])
    np.testing.assert_array_equal(q[:, IDX["RShoulderPitch"]], [PITCH_DOWN, PITCH_UP, PITCH_UP])
    for name in ("LElbowYaw", "LWristYaw", "RElbowYaw", "RWristYaw"):
        assert not q[:, IDX[name]].any()
    up = planar_to_joints(planar, np.array([True, False]), method="planar")
    np.testing.assert_array_equal(up[:, IDX["LShoulderPitch"]], PITCH_UP)
    np.testing.assert_array_equal(planar_to_joints(planar, method="planar")[:, IDX["LShoulderPitch"]], PITCH_DOWN)


@pytest.mark.parametrize("method", ["3d", "planar"])
def test_the_two_arms_are_mirror_images(method: str) -> None:
    planar = np.array([[40.0, -30.0, -40.0, 30.0], [60.0, -150.0, -60.0, 150.0]])
    q = planar_to_joints(planar, np.array([True, True]), method=method)
    np.testing.assert_allclose(q[:, 5:], q[:, :5] * [1, -1, -1, -1, 1], atol=1e-12)


def test_reachable_box_reflects_the_elbow_offset() -> None:
    # 15 mm beside the upper-arm axis: about 4.7 deg (plus the 0.5 deg joint limit) can never be shown
    assert 5.0 < BOX[0, 0] < 5.6 and BOX[0, 1] == 90.0
    np.testing.assert_allclose(BOX[2], -BOX[0][::-1])
    np.testing.assert_allclose(BOX[3], -BOX[1][::-1])


@pytest.mark.parametrize(("planar", "flags", "match"), [
    (np.zeros((3, 5)), None, "shape"),
    (np.full((2, 4), np.nan), None, "non-finite"),
    (np.zeros((2, 4)), np.zeros((2, 2)), "bool"),
    (np.zeros((2, 4)), np.zeros((3, 2), dtype=bool), "shape"),
])
def test_bad_input_is_named(planar: np.ndarray, flags: np.ndarray | None, match: str) -> None:
    with pytest.raises(PepperSimError, match=match):
        planar_to_joints(planar, flags)


def test_class_majority_of_the_real_training_data(icdl_dir) -> None:
    train = load_icdl2022(icdl_dir).where(split="train")
    majority = arm_up_from_majority(train)
    assert set(majority) == {"wave", "dance", "fly"}
    np.testing.assert_array_equal(majority["wave"], [True, False])  # the waving (robot-left) arm is raised
    np.testing.assert_array_equal(majority["dance"], [True, True])
    np.testing.assert_array_equal(majority["fly"], [False, False])


def test_majority_needs_flags() -> None:
    motions = Motions.from_sequences([np.zeros((3, 4))], ["wave"])
    with pytest.raises(MotionFileError, match="arm_up"):
        arm_up_from_majority(motions)
