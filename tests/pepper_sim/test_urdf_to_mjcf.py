"""The URDF to MJCF converter: any joint type, meshes and fallbacks, SoftBank's full URDF, errors, the CLI."""

from __future__ import annotations

import struct
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yourdfpy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from experiments.cli import main
from pepper_sim.errors import PepperSimError
from pepper_sim.robot.joints import ARM_JOINTS, MODEL_JOINTS, robot_path, urdf_path
from pepper_sim.robot.mjcf_servo import ServoGains, ServoTuning
from pepper_sim.robot.urdf_to_mjcf import convert_urdf

TINY = """<?xml version="1.0"?>
<robot name="tiny">
  <material name="red"><color rgba="1 0 0 1"/></material>
  <link name="base">
    <inertial><mass value="2"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
    <visual><geometry><box size="0.2 0.2 0.1"/></geometry><material name="red"/></visual>
    <collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="carriage"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.3"/><axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="0.3" velocity="0.5" effort="40"/>
  </joint>
  <link name="carriage">
    <inertial><origin xyz="0.01 0 0"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
    <visual><geometry><mesh filename="meshes/tetra.stl" scale="2 2 2"/></geometry></visual>
    <collision><geometry><mesh filename="package://tiny_description/meshes/tetra.stl"/></geometry></collision>
  </link>
  <joint name="spin" type="continuous">
    <parent link="carriage"/><child link="rotor"/>
    <origin xyz="0.05 0 0.02" rpy="0.1 0.2 0.3"/><axis xyz="0 0 2"/>
    <limit velocity="6" effort="3"/>
  </joint>
  <link name="rotor">
    <inertial><origin xyz="0 0 0.01" rpy="0.4 0 0"/><mass value="0.2"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0002"/></inertial>
    <visual><geometry><mesh filename="meshes/missing_part.dae"/></geometry></visual>
    <visual><geometry><cylinder radius="0.02" length="0.1"/></geometry></visual>
  </link>
  <joint name="finger" type="revolute">
    <parent link="rotor"/><child link="tip"/>
    <origin xyz="0 0.03 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1.2" velocity="2" effort="0.5"/>
  </joint>
  <link name="tip">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
    <visual><geometry><sphere radius="0.01"/></geometry></visual>
  </link>
  <joint name="twin" type="revolute">
    <parent link="rotor"/><child link="twin_tip"/>
    <origin xyz="0 -0.03 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" velocity="2" effort="0.5"/>
    <mimic joint="finger" multiplier="-0.5" offset="0.1"/>
  </joint>
  <link name="twin_tip">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="tip"/><child link="tool"/><origin xyz="0.02 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
"""


def _write_stl(path: Path) -> None:
    """A binary STL tetrahedron (4 triangles)."""
    v = np.array([[0, 0, 0], [0.02, 0, 0], [0, 0.02, 0], [0, 0, 0.02]], dtype=np.float32)
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
    out = bytearray(b"\0" * 80 + struct.pack("<I", len(faces)))
    for f in faces:
        out += struct.pack("<3f", 0, 0, 0) + v[list(f)].tobytes() + b"\0\0"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(bytes(out))


@pytest.fixture()
def tiny_urdf(tmp_path: Path) -> Path:
    """A small URDF with prismatic, continuous, revolute, mimic and fixed joints, one real and one missing mesh."""
    _write_stl(tmp_path / "meshes" / "tetra.stl")
    path = tmp_path / "tiny.urdf"
    path.write_text(TINY)
    return path


def _convert(path: Path, **kwargs) -> str:
    with pytest.warns(UserWarning, match=r"mesh file\(s\) not found"):
        return convert_urdf(path, **kwargs)


def test_committed_mjcf_equals_a_fresh_conversion():
    """models/pepper_arms.xml is exactly what `pepper-imitate build-model` writes from the URDF today."""
    assert robot_path().read_text() == convert_urdf(urdf_path()), "run `pepper-imitate build-model`"


def test_output_follows_menagerie_style():
    """autolimits, visual/collision/size classes, <position> actuators named after their joints, home key."""
    root = ET.fromstring(robot_path().read_text())
    assert root.find("compiler").get("autolimits") == "true"
    classes = {d.get("class") for d in root.iter("default") if d.get("class")}
    assert {"visual", "collision", "large", "medium", "small"} <= classes
    actuators = list(root.find("actuator"))
    assert [a.tag for a in actuators] == ["position"] * len(MODEL_JOINTS)
    assert all(a.get("name") == a.get("joint") and a.get("class") for a in actuators)
    assert [a.get("name") for a in actuators] == list(MODEL_JOINTS)
    assert root.find("keyframe/key").get("name") == "home"
    visual = [g for g in root.iter("geom") if g.get("class") == "visual"]
    collision = [g for g in root.iter("geom") if g.get("class") == "collision"]
    assert len(visual) > len(collision) > 20


def test_every_joint_type_meshes_and_fallback(tiny_urdf: Path):
    """Prismatic -> slide with range, continuous -> unlimited hinge, mimic -> equality, meshes loaded or replaced."""
    model = mujoco.MjModel.from_xml_string(_convert(tiny_urdf))
    assert [model.joint(i).name for i in range(model.njnt)] == ["slide", "spin", "finger", "twin"]
    assert model.jnt_type.tolist() == [mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE,
                                       mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_HINGE]
    assert model.jnt_range[0].tolist() == [-0.2, 0.3] and model.jnt_limited[0]
    assert not model.jnt_limited[1]
    np.testing.assert_allclose(model.jnt_axis[1], [0, 0, 1])  # normalised
    assert model.nu == 3 and model.neq == 1  # the mimic joint has no actuator
    assert model.actuator("spin").ctrllimited == 0
    np.testing.assert_allclose(model.actuator("slide").forcerange, [-40, 40])
    np.testing.assert_allclose(model.numeric("velocity_limit_spin").data, [6.0])
    # The STL exists (relative and package:// paths, two scales -> two assets); the .dae does not.
    assert model.nmesh == 2
    assert sorted(model.mesh_vertnum.tolist()) == [4, 4]
    rotor_geoms = [i for i in range(model.ngeom) if model.geom_bodyid[i] == model.body("rotor").id]
    assert [model.geom_type[i] for i in rotor_geoms] == [mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CYLINDER]
    assert model.body("tool").parentid == model.body("tip").id  # fixed joint: a welded child body
    assert model.material("red").rgba.tolist() == [1, 0, 0, 1]


def test_tiny_forward_kinematics_and_mimic_follow_the_urdf(tiny_urdf: Path):
    """Body poses equal yourdfpy's at random configurations; the mimic joint tracks its master in simulation."""
    model = mujoco.MjModel.from_xml_string(_convert(tiny_urdf))
    data = mujoco.MjData(model)
    urdf = yourdfpy.URDF.load(str(tiny_urdf), load_meshes=False, build_scene_graph=True)
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = {"slide": rng.uniform(-0.2, 0.3), "spin": rng.uniform(-6, 6), "finger": rng.uniform(-1, 1.2)}
        q["twin"] = -0.5 * q["finger"] + 0.1
        urdf.update_cfg(np.array([q[n] for n in urdf.actuated_joint_names]))
        for name, value in q.items():
            data.qpos[model.joint(name).qposadr[0]] = value
        mujoco.mj_kinematics(model, data)
        for link in ("carriage", "rotor", "tip", "twin_tip", "tool"):
            expected = urdf.get_transform(frame_to=link, frame_from="base")
            np.testing.assert_allclose(data.body(link).xpos, expected[:3, 3], atol=1e-6)
            np.testing.assert_allclose(data.body(link).xmat.reshape(3, 3), expected[:3, :3], atol=1e-5)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.ctrl[model.actuator("finger").id] = 0.8
    for _ in range(1000):
        mujoco.mj_step(model, data)
    finger, twin = (data.qpos[model.joint(n).qposadr[0]] for n in ("finger", "twin"))
    assert finger == pytest.approx(0.8, abs=0.02)
    assert twin == pytest.approx(-0.5 * finger + 0.1, abs=1e-3)


def test_official_urdf_converts_with_the_non_arm_joints_frozen(official_urdf_path: Path):
    """SoftBank's 118-joint URDF (no meshes) converts keeping only the arms; its FK equals yourdfpy's."""
    xml = _convert(official_urdf_path, joints=list(ARM_JOINTS))
    assert xml == _convert(official_urdf_path, joints=list(ARM_JOINTS))  # deterministic
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    urdf = yourdfpy.URDF.load(str(official_urdf_path), load_meshes=False, build_scene_graph=True)
    assert [model.joint(i).name for i in range(model.njnt)] == list(ARM_JOINTS)
    assert [model.actuator(i).name for i in range(model.nu)] == list(ARM_JOINTS)
    assert model.nbody - 1 == len(urdf.link_map) and model.neq == 0
    for site in ("LShoulder_site", "RWrist_site"):
        assert model.site(site).id >= 0
    assert model.cam("CameraTop").id >= 0
    rng = np.random.default_rng(3)
    links = [model.body(i).name for i in range(1, model.nbody)]
    lo, hi = model.jnt_range.T
    for _ in range(10):
        q = rng.uniform(lo, hi)
        cfg = dict(zip(ARM_JOINTS, q, strict=True))
        urdf.update_cfg(np.array([cfg.get(n, 0.0) for n in urdf.actuated_joint_names]))
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        for link in links:
            expected = urdf.get_transform(frame_to=link, frame_from="base_footprint")[:3, 3]
            np.testing.assert_allclose(data.body(link).xpos, expected, atol=1e-6, err_msg=link)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    for _ in range(250):
        mujoco.mj_step(model, data)
    assert not data.warning.number.any()


def test_official_urdf_with_every_joint_kept_simulates(official_urdf_path: Path):
    """All 20 actuated joints kept: 28 finger joints mimic their hand through equality constraints."""
    model = mujoco.MjModel.from_xml_string(_convert(official_urdf_path))
    assert model.nu == 20 and model.neq == 28
    assert not model.jnt_limited[model.joint("WheelFL").id]
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.ctrl[model.actuator("LHand").id] = 0.9
    for _ in range(500):
        mujoco.mj_step(model, data)
    assert not data.warning.number.any()
    hand = data.qpos[model.joint("LHand").qposadr[0]]
    assert hand == pytest.approx(0.9, abs=0.01)
    assert data.qpos[model.joint("LFinger23").qposadr[0]] == pytest.approx(0.872665 * hand, abs=1e-3)


@pytest.mark.parametrize(
    ("edit", "joints", "message"),
    [
        (None, ["slide", "nope"], r"tiny\.urdf: field 'joints': value 'nope' is not a joint"),
        (None, ["twin"], r"field 'joints': value 'twin' mimics 'finger'"),
        (None, ["tool_mount"], r"value 'tool_mount' is a fixed joint"),
        (('<limit lower="-1" upper="1.2"', '<limit lower="1.2" upper="-1"'), None,
         r"joint 'finger': limit lower=1.2 is not below upper=-1"),
        (('<parent link="tip"/>', '<parent link="ghost"/>'), None, r"joint 'tool_mount': link 'ghost' is not defined"),
        (('type="continuous"', 'type="floating"'), None, r"joint 'spin': type 'floating' is not supported"),
        (('<inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/>'
          '</inertial>', ''), None,
         r"tiny\.urdf: MuJoCo rejects the converted model: Error: mass and inertia of moving bodies"),
    ],
)
def test_bad_input_names_file_field_and_value(tiny_urdf: Path, edit, joints, message):
    """Each malformed URDF or selection raises one PepperSimError (a ValueError) naming what is wrong."""
    if edit is not None:
        tiny_urdf.write_text(TINY.replace(*edit))
    with pytest.raises(PepperSimError, match=message):
        convert_urdf(tiny_urdf, joints=joints)


def test_missing_or_unreadable_urdf(tmp_path: Path):
    with pytest.raises(FileNotFoundError, match=r"absent\.urdf: URDF not found"):
        convert_urdf(tmp_path / "absent.urdf")
    garbage = tmp_path / "garbage.urdf"
    garbage.write_text("<robot><link")
    with pytest.raises(PepperSimError, match=r"garbage\.urdf: not a readable URDF"):
        convert_urdf(garbage)


def test_servo_tuning_sets_the_classes_and_is_validated(tiny_urdf: Path):
    tuning = ServoTuning(small=ServoGains(kp=7.0, kv=0.5, armature=0.003, damping=0.02))
    model = mujoco.MjModel.from_xml_string(_convert(tiny_urdf, tuning=tuning))
    finger = model.actuator("finger")
    assert finger.gainprm[0] == 7.0 and finger.biasprm[1:3].tolist() == [-7.0, -0.5]
    assert model.dof_armature[model.joint("finger").dofadr[0]] == 0.003
    assert model.actuator("slide").gainprm[0] == tuning.large.kp  # effort 40 N m -> large
    with pytest.raises(PepperSimError, match=r"^ServoGains\.kp: 0\.0 is invalid \(must be a finite number in \(0"):
        ServoGains(kp=0.0, kv=1.0, armature=0.0, damping=0.0)
    with pytest.raises(PepperSimError, match=r"^ServoGains\.damping: nan is invalid \(must be a finite number in \[0"):
        ServoGains(kp=1.0, kv=1.0, armature=0.0, damping=float("nan"))
    with pytest.raises(PepperSimError, match=r"ServoTuning\.medium_min_effort: 5\.0 is invalid \(must be below large_"):
        ServoTuning(medium_min_effort=5.0, large_min_effort=4.0)


def test_gravity_compensation_goes_through_the_motors(tiny_urdf: Path):
    """Bodies with mass that a kept joint moves carry gravcomp, joints route it through their actuator and clip
    the sum to +-effort (actuatorfrcrange); frozen bodies carry none. Off, neither is written."""
    model = mujoco.MjModel.from_xml_string(_convert(tiny_urdf, joints=["spin"]))
    moving = [b for b in range(model.nbody) if model.body_weldid[b] != 0 and model.body_mass[b] > 0]
    assert len(moving) == 3 and all(model.body_gravcomp[b] == 1.0 for b in moving)  # rotor, tip, twin_tip
    assert all(model.body_gravcomp[b] == 0.0 for b in range(model.nbody) if b not in moving)
    spin = model.joint("spin")
    assert model.jnt_actgravcomp[spin.id] == 1
    assert model.jnt_actfrclimited[spin.id] and model.jnt_actfrcrange[spin.id].tolist() == (
        [-model.actuator("spin").forcerange[1], model.actuator("spin").forcerange[1]])
    off = mujoco.MjModel.from_xml_string(_convert(tiny_urdf, tuning=ServoTuning(gravity_compensation=False)))
    assert not off.body_gravcomp.any() and not off.jnt_actgravcomp.any()
    with pytest.raises(PepperSimError, match=r"ServoTuning\.gravity_compensation: 1 is invalid"):
        ServoTuning(gravity_compensation=1)


def test_build_model_command(tiny_urdf: Path, tmp_path: Path, capsys):
    """`pepper-imitate build-model` writes the conversion; a bad --joints exits 2 with the error."""
    out = tmp_path / "out" / "tiny.xml"
    with pytest.warns(UserWarning, match="mesh"):
        assert main(["build-model", "--urdf", str(tiny_urdf), "--out", str(out), "--joints", "spin", "finger"]) == 0
    model = mujoco.MjModel.from_xml_path(str(out))
    assert [model.actuator(i).name for i in range(model.nu)] == ["spin", "finger"]
    assert [model.joint(i).name for i in range(model.njnt)] == ["spin", "finger", "twin"]  # slide frozen
    assert f"{out}: 6 bodies, 3 joints, 2 position actuators" in capsys.readouterr().out
    assert main(["build-model", "--urdf", str(tiny_urdf), "--out", str(out), "--joints", "elbow"]) == 2
    assert "field 'joints': value 'elbow'" in capsys.readouterr().err


_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed")


@st.composite
def _random_tree(draw) -> tuple[str, dict[str, float]]:
    """A random URDF tree (2-6 links, any joint type, origins, rpy and axes) and a configuration in its limits."""
    finite = {"allow_nan": False, "allow_infinity": False}
    n = draw(st.integers(2, 6))
    parts = ['<robot name="random">']
    cfg: dict[str, float] = {}
    for i in range(n):
        parts.append(f'<link name="l{i}"><inertial><mass value="0.3"/><inertia ixx="0.001" ixy="0" ixz="0" '
                     f'iyy="0.001" iyz="0" izz="0.001"/></inertial></link>')
        if i == 0:
            continue
        kind = draw(st.sampled_from(_JOINT_TYPES))
        parent = draw(st.integers(0, i - 1))
        xyz = draw(st.lists(st.floats(-0.3, 0.3, **finite), min_size=3, max_size=3))
        rpy = draw(st.lists(st.floats(-3.1, 3.1, **finite), min_size=3, max_size=3))
        axis = draw(st.lists(st.floats(-1, 1, **finite), min_size=3, max_size=3).filter(
            lambda a: np.linalg.norm(a) > 0.1))
        axis = (np.asarray(axis) / np.linalg.norm(axis)).tolist()  # unit, as URDF asks (yourdfpy does not normalise)
        lo = draw(st.floats(-2.0, 0.0, **finite))
        hi = lo + draw(st.floats(0.1, 2.0, **finite))
        if kind != "fixed":
            cfg[f"j{i}"] = draw(st.floats(lo, hi, **finite)) if kind != "continuous" else draw(st.floats(-6, 6))
        parts.append(
            f'<joint name="j{i}" type="{kind}"><parent link="l{parent}"/><child link="l{i}"/>'
            f'<origin xyz="{" ".join(map(repr, xyz))}" rpy="{" ".join(map(repr, rpy))}"/>'
            f'<axis xyz="{" ".join(map(repr, axis))}"/>'
            f'<limit lower="{lo!r}" upper="{hi!r}" velocity="1" effort="2"/></joint>'
        )
    parts.append("</robot>")
    return "\n".join(parts), cfg


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(tree=_random_tree())
def test_random_urdf_trees_convert_with_the_same_forward_kinematics(tree, tmp_path: Path):
    """Any tree of revolute/continuous/prismatic/fixed joints: MuJoCo's body poses equal yourdfpy's link poses.

    Tolerance 1e-5: MuJoCo's XML writer keeps 6 significant digits of each rotation (Pepper's own model,
    whose only tilted joint is the elbow, meets 1e-6 in test_kinematics)."""
    text, cfg = tree
    path = tmp_path / "random.urdf"
    path.write_text(text)
    model = mujoco.MjModel.from_xml_string(convert_urdf(path))
    data = mujoco.MjData(model)
    assert sorted(model.joint(i).name for i in range(model.njnt)) == sorted(cfg)
    for name, value in cfg.items():
        data.qpos[model.joint(name).qposadr[0]] = value
    mujoco.mj_kinematics(model, data)
    urdf = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True)
    urdf.update_cfg(np.array([cfg[n] for n in urdf.actuated_joint_names]))
    for i in range(1, model.nbody):
        link = model.body(i).name
        expected = urdf.get_transform(frame_to=link, frame_from="l0")
        np.testing.assert_allclose(data.xpos[i], expected[:3, 3], atol=1e-5, err_msg=link)
        np.testing.assert_allclose(data.xmat[i].reshape(3, 3), expected[:3, :3], atol=1e-5, err_msg=link)
