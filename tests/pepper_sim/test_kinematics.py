"""Forward kinematics: the MJCF equals the URDF (yourdfpy), and our URDF equals SoftBank's official one."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import yourdfpy

from pepper_sim.robot.joints import ARM_JOINTS, HEAD_JOINTS, MODEL_JOINTS, robot_path, urdf_path

TOL_M = 1e-6
# Our link -> the official URDF's link at the same frame.
SAME_FRAMES = {
    "torso": "torso", "Hip": "Hip", "Pelvis": "Pelvis", "Tibia": "Tibia", "base_footprint": "base_footprint",
    "Neck": "Neck", "Head": "Head", "CameraTop": "CameraTop_frame",
    "LShoulder": "LShoulder", "LBicep": "LBicep", "LElbow": "LElbow", "LForeArm": "LForeArm",
    "l_wrist": "l_wrist", "l_hand": "l_hand",
    "RShoulder": "RShoulder", "RBicep": "RBicep", "RElbow": "RElbow", "RForeArm": "RForeArm",
    "r_wrist": "r_wrist", "r_hand": "r_hand",
}


def _load(path) -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True)


def _random_configs(urdf: yourdfpy.URDF, names: list[str], n: int, seed: int) -> np.ndarray:
    """n uniform configurations of the named joints inside their URDF limits."""
    rng = np.random.default_rng(seed)
    lo = np.array([urdf.joint_map[j].limit.lower for j in names])
    hi = np.array([urdf.joint_map[j].limit.upper for j in names])
    return rng.uniform(lo, hi, size=(n, len(names)))


def _urdf_frames(urdf: yourdfpy.URDF, cfg: dict[str, float], links: list[str], base: str) -> np.ndarray:
    """(len(links), 4, 4) link poses in the frame of ``base`` at a configuration (other joints at 0)."""
    full = np.zeros(len(urdf.actuated_joint_names))
    for i, name in enumerate(urdf.actuated_joint_names):
        full[i] = cfg.get(name, 0.0)
    urdf.update_cfg(full)
    return np.stack([urdf.get_transform(frame_to=link, frame_from=base) for link in links])


def test_mjcf_forward_kinematics_equals_urdf_at_random_configurations():
    """Every body of the generated MJCF sits at its URDF link's pose, at 60 random in-limit configurations."""
    urdf = _load(urdf_path())
    model = mujoco.MjModel.from_xml_path(str(robot_path()))
    data = mujoco.MjData(model)
    names = [model.joint(i).name for i in range(model.njnt)]
    assert names == list(MODEL_JOINTS)
    links = [model.body(i).name for i in range(1, model.nbody)]
    assert sorted(links) == sorted(urdf.link_map)
    configs = _random_configs(urdf, names, 60, seed=1)
    worst_pos = worst_rot = 0.0
    for q in configs:
        data.qpos[model.jnt_qposadr] = q
        mujoco.mj_kinematics(model, data)
        expected = _urdf_frames(urdf, dict(zip(names, q, strict=True)), links, "base_footprint")
        ids = [model.body(link).id for link in links]
        worst_pos = max(worst_pos, np.abs(data.xpos[ids] - expected[:, :3, 3]).max())
        worst_rot = max(worst_rot, np.abs(data.xmat[ids].reshape(-1, 3, 3) - expected[:, :3, :3]).max())
    assert worst_pos < TOL_M, f"link origins differ by up to {worst_pos:.2e} m"
    assert worst_rot < 1e-5, f"link orientations differ by up to {worst_rot:.2e}"


def test_our_urdf_has_the_official_kinematics(official_urdf_path):
    """Our arm and head chains give the official link positions at 60 random arm and head configurations."""
    ours, official = _load(urdf_path()), _load(official_urdf_path)
    names = list(ARM_JOINTS + HEAD_JOINTS)
    configs = _random_configs(official, names, 60, seed=2)
    worst = 0.0
    for q in configs:
        cfg = dict(zip(names, q, strict=True))
        a = _urdf_frames(ours, cfg, list(SAME_FRAMES), "base_footprint")
        b = _urdf_frames(official, cfg, list(SAME_FRAMES.values()), "base_footprint")
        worst = max(worst, np.abs(a[:, :3, 3] - b[:, :3, 3]).max())
        np.testing.assert_allclose(a[:, :3, :3], b[:, :3, :3], atol=1e-9)
    assert worst < TOL_M, f"link positions differ from the official URDF by up to {worst:.2e} m"


def test_our_urdf_limits_axes_and_masses_are_the_official_ones(official_urdf_path):
    """Joint origins, axes, limits and the moving links' masses equal SoftBank's values."""
    ours, official = _load(urdf_path()), _load(official_urdf_path)
    for name in ARM_JOINTS + HEAD_JOINTS:
        a, b = ours.joint_map[name], official.joint_map[name]
        assert (a.parent, a.child, a.type) == (b.parent, b.child, b.type)
        np.testing.assert_allclose(a.origin, b.origin, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(a.axis, b.axis, atol=1e-12, err_msg=name)
        for field in ("lower", "upper", "velocity", "effort"):
            assert getattr(a.limit, field) == getattr(b.limit, field), (name, field)
        assert ours.link_map[a.child].inertial.mass == official.link_map[b.child].inertial.mass, a.child


def test_shoulders_stand_at_their_real_height():
    """The fixed leg chain puts the shoulder joints 0.907 m above the floor, the head camera at 1.153 m."""
    model = mujoco.MjModel.from_xml_path(str(robot_path()))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert data.body("base_footprint").xpos == pytest.approx([0, 0, 0], abs=1e-9)
    assert data.body("LShoulder").xpos[2] == pytest.approx(0.334 + 0.268 + 0.079 + 0.22582, abs=1e-9)
    assert data.body("RShoulder").xpos[2] == pytest.approx(0.334 + 0.268 + 0.079 + 0.22582, abs=1e-9)
    head_cam = data.cam("CameraTop").xpos
    assert head_cam[2] == pytest.approx(0.681 + 0.3089 + 0.16284, abs=1e-6)
