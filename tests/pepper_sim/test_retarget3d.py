"""3D retargeting: the picture round trip, continuity, limits, self-collision, bad input (real MuJoCo model)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pepper_sim.errors import PepperSimError
from pepper_sim.files.importers import load_icdl2022
from pepper_sim.retarget.frontal import joints_to_columns, picture_deg, picture_error_deg, planar_to_joints, retarget
from pepper_sim.retarget.solve3d import arm_geometry, arm_spheres, arms_gap, body_gap, left_frame
from pepper_sim.robot.joints import ARM_JOINTS, limit_arrays
from pepper_sim.sim.execute import execute_planar
from pepper_sim.sim.safety import SafetyLimits
from pepper_sim.sim.simulator import PepperSimulator

LIMITS = SafetyLimits.from_urdf()
VELOCITY = limit_arrays()["velocity"]


@st.composite
def pictures(draw: st.DrawFn, frames: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """(frames, 4) planar degrees the arms can show (shoulders 10..90 deg out, bends 0..175) and flags."""
    shoulder = draw(arrays(np.float64, (frames, 2), elements=st.floats(10.0, 90.0)))
    bend = draw(arrays(np.float64, (frames, 2), elements=st.floats(0.0, 175.0)))
    flags = draw(arrays(np.bool_, (frames, 2)))
    return np.column_stack([shoulder[:, 0], -bend[:, 0], -shoulder[:, 1], bend[:, 1]]), flags


@settings(max_examples=100, deadline=None)
@given(pictures())
def test_round_trip_shows_the_picture_and_the_flags(sample: tuple[np.ndarray, np.ndarray]) -> None:
    planar, flags = sample
    solution = retarget(planar, flags, fps=1.0)  # 1 s between frames: any step is within the velocity limits
    joints = solution.joints
    assert np.all(joints >= LIMITS.low) and np.all(joints <= LIMITS.high)  # nothing left to clamp
    shown = joints_to_columns(joints)  # MuJoCo's forward kinematics, the inverse retargeting
    # pictures whose every configuration touches the body (a hand folded into the chest) are not shown: the arm
    # holds its last clear pose and says so
    geo = arm_geometry()
    arms = left_frame(joints)
    assert body_gap(arm_spheres(arms, geo), geo).min() > 0.0
    held = np.repeat(solution.held, 2, axis=1)  # (T, 4): each arm's shoulder and elbow columns
    np.testing.assert_allclose(shown[:, :4][~held], planar[~held], atol=0.5)
    # the flag is honoured except where some 2D arm of the picture has the wrist level with the elbow (level counts
    # as above in the data)
    tilt = 90.0 - np.abs(planar[:, [0, 2]])
    bend = np.abs(planar[:, [1, 3]])
    level = np.minimum(np.abs(tilt - bend), np.abs(180.0 - tilt - bend)) < 0.01
    check = ~level & ~solution.held
    np.testing.assert_array_equal((shown[:, 4:6] > 50)[check], flags[check])
    np.testing.assert_allclose(solution.picture_error_deg, np.abs(shown[:, :4] - planar), atol=1e-6)


def test_bends_beyond_the_elbow_range_are_shown_by_leaning_towards_the_viewer() -> None:
    planar = np.array([[60.0, -170.0, -40.0, 150.0]])  # the planar method stops at about 94 deg of bend
    joints = planar_to_joints(planar, np.array([True, False]))
    np.testing.assert_allclose(picture_deg(joints)[0], planar, atol=1e-6)
    assert np.abs(np.degrees(joints[0, [ARM_JOINTS.index("LShoulderPitch"), ARM_JOINTS.index("RShoulderPitch")]])
                  ).min() < 80  # not in the frontal plane


def test_closed_form_picture_matches_mujoco() -> None:
    rng = np.random.default_rng(0)
    joints = rng.uniform(LIMITS.low, LIMITS.high, (100, 10))
    planar, up = picture_deg(joints)
    columns = joints_to_columns(joints)
    np.testing.assert_allclose(planar, columns[:, :4], atol=1e-9)
    np.testing.assert_array_equal(up, columns[:, 4:6] > 50)


def test_a_smooth_motion_gives_a_continuous_solution_within_the_velocity_limits() -> None:
    t = np.arange(60) / 10.0
    s = np.sin(2 * np.pi * 0.5 * t)
    planar = np.column_stack([50 + 30 * s, -90 - 70 * s, -45 + 25 * s, 80 + 60 * s])  # bends 20..160 deg
    solution = retarget(planar, None, fps=10.0)
    steps = np.abs(np.diff(solution.joints, axis=0))
    assert np.all(steps <= VELOCITY / 10.0), np.degrees(steps.max(axis=0))
    assert solution.picture_error_deg.max() < 1e-6
    assert not solution.velocity_shortened.any()
    # no branch flips: no joint moves by more than a quarter of the frame's velocity allowance on average
    assert np.all(steps.mean(axis=0) <= 0.25 * VELOCITY / 10.0)


def test_faster_than_the_motors_is_shortened_to_the_limit_and_reported() -> None:
    planar = np.array([[10.0, -10.0, -10.0, 10.0], [85.0, -170.0, -10.0, 10.0]] * 3)
    solution = retarget(planar, np.array([False, False]), fps=30.0)
    steps = np.abs(np.diff(solution.joints, axis=0))
    assert np.all(steps <= VELOCITY / 30.0 + 1e-12)
    assert solution.velocity_shortened[:, 0].any() and not solution.velocity_shortened[:, 1].any()
    assert solution.picture_error_deg[:, :2].max() > 5.0  # the report says how far off


def test_unreachable_pictures_get_the_nearest_one_and_say_how_far() -> None:
    planar = np.array([[-30.0, -20.0, -20.0, 20.0]])  # left elbow inward of the shoulder: no joint shows it
    solution = retarget(planar, np.array([False, False]))
    assert solution.out_of_reach[0, 0] and not solution.out_of_reach[0, 1]
    error = picture_error_deg(planar, solution.joints)[0]
    np.testing.assert_allclose(error, solution.picture_error_deg[0], atol=1e-9)
    assert 30.0 <= error[0] <= 45.0 and error[2:].max() < 1e-6  # the nearest: the shoulder at its reach
    assert np.all(solution.joints >= LIMITS.low) and np.all(solution.joints <= LIMITS.high)


def test_the_collision_spheres_are_conservative_against_mujoco() -> None:
    """Wherever MuJoCo finds an arm touching the torso, hip, pelvis, neck or head, the check reports a gap <= 0."""
    sim = PepperSimulator()
    model, data = sim.model, mujoco.MjData(sim.model)
    geo = arm_geometry()
    left = np.array([ARM_JOINTS.index(f"L{j}") for j in ("ShoulderPitch", "ShoulderRoll", "ElbowYaw", "ElbowRoll")])
    rng = np.random.default_rng(1)
    q = rng.uniform(geo.low, geo.high, (3000, 4))
    gaps = body_gap(arm_spheres(q, geo), geo)
    body = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in ("torso", "Hip", "Pelvis", "Neck", "Head")}
    touching = 0
    for row, gap in zip(q, gaps, strict=True):
        data.qpos[:] = model.key_qpos[sim.home_key]
        data.qpos[sim.arm_qpos[left]] = row
        mujoco.mj_forward(model, data)
        contact = any({int(model.geom_bodyid[c.geom1]), int(model.geom_bodyid[c.geom2])} & body
                      and c.dist < 0 for c in data.contact[: data.ncon])
        if contact:
            touching += 1
            assert gap <= 0.0, (np.degrees(row), gap)
    assert touching > 20  # the random poses do reach the body: the check is exercised


def test_real_demos_are_planned_clear_of_the_body_and_the_other_arm(icdl_dir) -> None:
    train = load_icdl2022(icdl_dir).where(split="train")
    geo = arm_geometry()
    for i in range(len(train)):
        joints = planar_to_joints(train.sequence(i), train.arm_up[i, : train.lengths[i]], fps=train.fps)
        arms = left_frame(joints)
        spheres = arm_spheres(arms, geo)
        assert body_gap(spheres, geo).min() > 0.0, i
        assert arms_gap(spheres[0], spheres[1]).min() > 0.0, i


@pytest.mark.parametrize(("planar", "flags", "match"), [
    (np.array([[10.0, -10.0, -10.0, 10.0], [np.nan, -10.0, -10.0, 10.0]]), None, "planar_deg.*frame 1"),
    (np.array([[10.0, -10.0, -10.0, 10.0]] * 3 + [[10.0, np.inf, -10.0, 10.0]]), None, "planar_deg.*frame 3"),
    (np.zeros((0, 4)), None, "planar_deg.*T >= 1"),
    (np.zeros((3, 4)), np.zeros((3, 2)), "arm_up.*bool"),
    (np.zeros((3, 4)), np.zeros((2, 2), dtype=bool), "arm_up.*shape"),
    (np.zeros((3, 4)), np.zeros((3, 3), dtype=bool), "arm_up.*shape"),
])
def test_bad_input_is_named_and_nothing_reaches_the_motors(planar: np.ndarray, flags: np.ndarray | None,
                                                            match: str) -> None:
    sim = PepperSimulator()
    before = (sim.data.time, sim.command_rad, sim.data.qpos.copy())
    for method in ("3d", "planar"):
        with pytest.raises(PepperSimError, match=match):
            execute_planar(planar, flags, sim=sim, method=method)
    assert sim.data.time == before[0]
    np.testing.assert_array_equal(sim.command_rad, before[1])
    np.testing.assert_array_equal(sim.data.qpos, before[2])


def test_unknown_method_is_named() -> None:
    with pytest.raises(PepperSimError, match="field 'retarget'"):
        planar_to_joints(np.zeros((2, 4)), method="2.5d")
