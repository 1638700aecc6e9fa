"""The generated Pepper model and scene: loads and steps cleanly, URDF limits, home, servos, contacts, cameras."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import yourdfpy

from pepper_sim.robot.joints import (
    ARM_JOINTS,
    HOME,
    LIMITS,
    MODEL_JOINTS,
    SITE_LINKS,
    SITES,
    home_vector,
    limit_arrays,
    model_velocity_limits,
    read_urdf_limits,
    robot_path,
    scene_path,
    urdf_path,
)
from pepper_sim.robot.urdf_to_mjcf import TIMESTEP

ALL = MODEL_JOINTS  # the arms with their hands, then the head


@pytest.fixture(scope="module")
def scene() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(scene_path()))


def _ids(model: mujoco.MjModel, names=ARM_JOINTS) -> tuple[np.ndarray, np.ndarray]:
    """qpos addresses and actuator ids of the named joints."""
    return (np.array([model.joint(n).qposadr[0] for n in names]), np.array([model.actuator(n).id for n in names]))


def _group(model: mujoco.MjModel, body: int) -> str:
    """'L' or 'R' arm, 'head', or 'body' (torso and legs) of a body id."""
    name = model.body(body).name
    if name.startswith(("L", "l_")):
        return "L"
    if name.startswith(("R", "r_")):
        return "R"
    return "head" if name in ("Neck", "Head", "CameraTop") else "body"


def _contact_groups(model: mujoco.MjModel, data: mujoco.MjData) -> set[tuple[str, str]]:
    return {tuple(sorted((_group(model, model.geom_bodyid[c.geom1]), _group(model, model.geom_bodyid[c.geom2]))))
            for c in data.contact[: data.ncon]}


def test_scene_steps_2s_of_random_control_without_any_warning(scene):
    """Random targets inside ctrlrange, new every 0.1 s, for 2 s: no MuJoCo warning, joints stay in range."""
    data = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, data, scene.key("home").id)
    rng = np.random.default_rng(0)
    lo, hi = scene.actuator_ctrlrange.T
    steps_per_target = round(0.1 / scene.opt.timestep)
    assert scene.opt.timestep == TIMESTEP
    for _ in range(20):
        data.ctrl[:] = rng.uniform(lo, hi)
        for _ in range(steps_per_target):
            mujoco.mj_step(scene, data)
            assert not data.warning.number.any(), dict(enumerate(data.warning.number))
    assert np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()
    lo_j, hi_j = scene.jnt_range.T
    assert (data.qpos >= lo_j - 0.02).all() and (data.qpos <= hi_j + 0.02).all()
    assert data.time == pytest.approx(2.0)


def test_joint_ranges_velocities_and_efforts_equal_the_urdf(scene):
    """Range, ctrlrange, forcerange = +-effort and the velocity numerics equal the URDF's limits, joint by joint."""
    urdf = yourdfpy.URDF.load(str(urdf_path()), load_meshes=False, build_scene_graph=False)
    assert sorted(urdf.actuated_joint_names) == sorted(ALL)
    assert [scene.joint(i).name for i in range(scene.njnt)] == list(ALL)
    assert [scene.actuator(i).name for i in range(scene.nu)] == list(ALL)
    for name in ALL:
        limit = urdf.joint_map[name].limit
        joint, act = scene.joint(name), scene.actuator(name)
        assert act.trnid[0] == joint.id and act.trntype == mujoco.mjtTrn.mjTRN_JOINT
        np.testing.assert_allclose(joint.range, [limit.lower, limit.upper], rtol=1e-9, err_msg=name)
        np.testing.assert_allclose(act.ctrlrange, [limit.lower, limit.upper], rtol=1e-9, err_msg=name)
        np.testing.assert_allclose(act.forcerange, [-limit.effort, limit.effort], rtol=1e-9, err_msg=name)
        assert joint.limited and act.ctrllimited and act.forcelimited
        assert LIMITS[name].velocity == limit.velocity and LIMITS[name].effort == limit.effort
    np.testing.assert_allclose(model_velocity_limits(scene, ALL), [urdf.joint_map[n].limit.velocity for n in ALL])
    arrays = limit_arrays()
    np.testing.assert_array_equal(arrays["lower"], [urdf.joint_map[n].limit.lower for n in ARM_JOINTS])
    assert read_urdf_limits(urdf_path()) == LIMITS


def test_home_keyframe_is_inside_every_range_with_the_arms_clear_of_the_body(scene):
    """home = HOME, inside the ranges, arms hanging (wrists below elbows below shoulders), nothing touching."""
    data = mujoco.MjData(scene)
    key = scene.key("home")
    qadr, aid = _ids(scene, ALL)
    np.testing.assert_allclose(key.qpos[qadr], [HOME[n] for n in ALL])
    np.testing.assert_allclose(key.ctrl[aid], [HOME[n] for n in ALL])
    lo, hi = scene.jnt_range.T
    assert ((key.qpos > lo) & (key.qpos < hi)).all()
    mujoco.mj_resetDataKeyframe(scene, data, key.id)
    mujoco.mj_forward(scene, data)
    assert data.ncon == 0
    for shoulder, elbow, wrist in SITES.values():
        z = [data.site(s).xpos[2] for s in (shoulder, elbow, wrist)]
        assert z[0] - z[1] > 0.17 and z[1] - z[2] > 0.14
    excluded = {(int(s) >> 16, int(s) & 0xFFFF) for s in scene.exclude_signature}
    arm = [g for g in range(scene.ngeom) if scene.geom_contype[g] and _group(scene, scene.geom_bodyid[g]) in "LR"]
    body = [g for g in range(scene.ngeom) if scene.geom_contype[g] and _group(scene, scene.geom_bodyid[g]) == "body"
            and scene.geom_bodyid[g] != 0]
    fromto = np.zeros(6)
    gap = min(mujoco.mj_geomDistance(scene, data, a, b, 0.5, fromto) for a in arm for b in body
              if tuple(sorted((scene.geom_bodyid[a], scene.geom_bodyid[b]))) not in excluded)
    assert gap > 0.04, f"arms hang {gap:.3f} m from the body"


def _steps(model: mujoco.MjModel, seconds: float) -> int:
    return round(seconds / model.opt.timestep)


def test_servos_hold_home_and_settle_without_oscillation(scene):
    """Held at home the arms stay within 0.1 deg; released 5 deg off, each joint returns without ringing:
    under 15 % overshoot, then within 0.05 deg for good after 0.3 s."""
    data = mujoco.MjData(scene)
    qadr, _ = _ids(scene)
    home = home_vector()
    mujoco.mj_resetDataKeyframe(scene, data, scene.key("home").id)
    for _ in range(_steps(scene, 2.0)):
        mujoco.mj_step(scene, data)
    assert np.degrees(np.abs(data.qpos[qadr] - home)).max() < 0.1
    assert np.abs(data.qvel).max() < 1e-3
    lim = limit_arrays()
    for sign in (1.0, -1.0):
        mujoco.mj_resetDataKeyframe(scene, data, scene.key("home").id)
        start = np.clip(home + sign * np.radians(5.0), lim["lower"], lim["upper"])
        data.qpos[qadr] = start
        error = []
        for _ in range(_steps(scene, 2.0)):
            mujoco.mj_step(scene, data)
            error.append(data.qpos[qadr] - home)
        error = np.degrees(np.array(error))
        step = np.degrees(start - home)
        final = error[-1]
        overshoot = np.max(-np.sign(step) * (error - final), axis=0)
        assert (overshoot <= 0.15 * np.abs(step) + 0.01).all(), dict(zip(ARM_JOINTS, overshoot.round(2), strict=True))
        assert np.abs(error[_steps(scene, 0.3):] - final).max() < 0.05  # settled for good within 0.3 s
        assert np.abs(final).max() < 0.1  # gravity sag of the servos


def test_the_motors_carry_a_stretched_arm(scene):
    """Arm stretched forwards: the servo holds it on target (no sag) while the motor's joint torque is the
    arm's weight, within the effort; the position servo itself adds nothing (gravity compensation)."""
    data = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, data, scene.key("home").id)
    pitch = scene.joint("LShoulderPitch")
    data.qpos[pitch.qposadr[0]] = 0.0
    data.ctrl[scene.actuator("LShoulderPitch").id] = 0.0
    for _ in range(_steps(scene, 1.0)):
        mujoco.mj_step(scene, data)
    dof = pitch.dofadr[0]
    assert abs(np.degrees(data.qpos[pitch.qposadr[0]])) < 0.01
    weight = data.qfrc_bias[dof]  # at rest: gravity only
    assert 1.0 < abs(weight) < scene.jnt_actfrcrange[pitch.id, 1]
    assert data.qfrc_actuator[dof] == pytest.approx(weight, abs=1e-3)
    assert abs(data.actuator_force[scene.actuator("LShoulderPitch").id]) < 1e-3


def test_saturated_servos_do_not_lock_into_a_limit_cycle(scene):
    """Thrown from 40 random states (up to 29 deg and 3 rad/s off home: the motors saturate), every joint is
    back at home and at rest after 1.5 s. A servo whose damping is too stiff for the step would keep
    flipping between +-effort from one step to the next instead."""
    data = mujoco.MjData(scene)
    qadr, _ = _ids(scene)
    dofs = np.array([scene.joint(n).dofadr[0] for n in ARM_JOINTS])
    home = home_vector()
    lim = limit_arrays()
    rng = np.random.default_rng(0)
    for _ in range(40):
        mujoco.mj_resetDataKeyframe(scene, data, scene.key("home").id)
        data.qpos[qadr] = np.clip(home + rng.uniform(-0.5, 0.5, len(qadr)), lim["lower"], lim["upper"])
        data.qvel[dofs] = rng.uniform(-3.0, 3.0, len(dofs))
        for _ in range(_steps(scene, 1.5)):
            mujoco.mj_step(scene, data)
        assert np.degrees(np.abs(data.qpos[qadr] - home)).max() < 0.05
        assert np.abs(data.qvel).max() < 1e-3


def test_self_collisions_are_detected_and_adjacent_links_are_not(scene):
    """Random postures touch arm/torso and arm/head; hands meet in front of the chest; linked parts never do."""
    data = mujoco.MjData(scene)
    rng = np.random.default_rng(0)
    lo, hi = scene.jnt_range.T
    seen: set[tuple[str, str]] = set()
    for _ in range(600):
        data.qpos[:] = rng.uniform(lo, hi)
        mujoco.mj_forward(scene, data)
        seen |= _contact_groups(scene, data)
        for c in data.contact[: data.ncon]:
            b1, b2 = scene.geom_bodyid[c.geom1], scene.geom_bodyid[c.geom2]
            assert b1 not in (scene.body_parentid[b2], b2) and b2 != scene.body_parentid[b1]
    assert {("L", "body"), ("R", "body"), ("L", "head"), ("R", "head")} <= seen
    folded = {"LShoulderPitch": 0.0, "LElbowRoll": -0.8, "RShoulderPitch": 0.0, "RElbowRoll": 0.8}
    mujoco.mj_resetDataKeyframe(scene, data, scene.key("home").id)
    for name, value in folded.items():
        data.qpos[scene.joint(name).qposadr[0]] = value
    mujoco.mj_forward(scene, data)
    assert ("L", "R") in _contact_groups(scene, data)


def test_sites_cameras_and_the_demonstrator_area(scene):
    """Sites at the joint centres, CameraTop looks ahead, `front` sees the robot, x >= 1.2 m stays clear."""
    data = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, data, scene.key("home").id)
    mujoco.mj_forward(scene, data)
    for side in SITES.values():
        for site in side:
            np.testing.assert_allclose(data.site(site).xpos, data.body(SITE_LINKS[site]).xpos, atol=1e-12)
            assert scene.site(site).group > 2  # hidden in renders
    head = data.cam("CameraTop")
    np.testing.assert_allclose(-head.xmat.reshape(3, 3)[:, 2], [1, 0, 0], atol=1e-9)  # looks along +x
    np.testing.assert_allclose(head.xmat.reshape(3, 3)[:, 1], [0, 0, 1], atol=1e-9)  # image up = world up
    assert head.xpos[2] > 1.1
    front = data.cam("front")
    view = -front.xmat.reshape(3, 3)[:, 2]
    for target in ("Head", "l_hand", "r_hand", "Tibia"):
        to = data.body(target).xpos - front.xpos
        angle = np.degrees(np.arccos(view @ to / np.linalg.norm(to)))
        assert angle < scene.cam("front").fovy[0] / 2, target
    assert 0.9 < front.xpos[0] < 1.2
    rng = np.random.default_rng(1)
    lo, hi = scene.jnt_range.T
    robot = [g for g in range(scene.ngeom) if scene.geom_bodyid[g] != 0]
    for _ in range(100):
        data.qpos[:] = rng.uniform(lo, hi)
        mujoco.mj_kinematics(scene, data)
        reach = data.geom_xpos[robot, 0] + scene.geom_rbound[robot]
        assert reach.max() < 1.2


def test_scene_includes_the_generated_robot(scene):
    robot = mujoco.MjModel.from_xml_path(str(robot_path()))
    assert scene.nbody == robot.nbody and scene.nu == robot.nu
    assert scene.geom("floor").type == mujoco.mjtGeom.mjGEOM_PLANE
    assert scene.nlight >= 1 and scene.cam("overview").id >= 0
