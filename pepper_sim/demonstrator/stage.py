"""The stage: the robot's scene with the demonstrator standing in front of Pepper, rendered from its head camera.

The figure is placed on the camera's optical axis at `DISTANCE` with its neck at the camera's height
and its frontal plane parallel to the image plane. A plane parallel to the image plane projects as a
similarity, so the planar angles survive the projection exactly (the paper's "planar motion" set-up)
and the only extraction errors are the detector's.

Rendering is flat: only an ambient headlight, no shadows, reflections, skybox, multisampling or floor
texture, so every pixel of a marker has exactly the marker's colour (and the CPU rasteriser is fast).
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from pepper_sim.demonstrator import skeleton
from pepper_sim.errors import PepperSimError
from pepper_sim.robot.joints import HOME, scene_path
from pepper_sim.sim.render import camera_id, make_renderer

DISTANCE = 2.0  # m from the camera to the figure's neck (inside the scene's clear area x in [1.2, 2.5])
CAMERA = "CameraTop"  # Pepper's forehead camera, as in the paper
WIDTH, HEIGHT = 320, 240  # default image size (pixels)
FLOOR_RGBA = (0.55, 0.52, 0.48, 1.0)  # flat floor colour of the demonstrator's render (no texture)
FLOOR_GRID = 2.0  # m, rendering grid of planes (the scene's fine grid costs ~100k quads per frame)


def _home_pose(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    for name, value in HOME.items():
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid >= 0:
            data.qpos[model.jnt_qposadr[jid]] = value
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)


def camera_frame(spec: mujoco.MjSpec, camera: str) -> tuple[np.ndarray, np.ndarray]:
    """World position (3,) and rotation (3, 3; columns right, up, backward) of ``camera`` at the home pose."""
    model = spec.compile()
    data = mujoco.MjData(model)
    _home_pose(model, data)
    cid = camera_id(model, camera)
    return data.cam_xpos[cid].copy(), data.cam_xmat[cid].reshape(3, 3).copy()


def human_placement(cam_pos: np.ndarray, cam_rot: np.ndarray, distance: float) -> tuple[np.ndarray, np.ndarray]:
    """Neck position and figure quaternion: on the optical axis, frontal plane parallel to the image."""
    right, up, back = cam_rot[:, 0], cam_rot[:, 1], cam_rot[:, 2]
    rot = np.stack([back, right, up], axis=1)  # figure x toward the camera, y = image right, z = image up
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(-1))
    return cam_pos - distance * back, quat


class Stage:
    """A compiled scene with the figure, and a renderer of the chosen camera."""

    def __init__(self, scene: str | Path | None = None, camera: str = CAMERA, width: int = WIDTH,
                 height: int = HEIGHT, distance: float = DISTANCE) -> None:
        path = Path(scene) if scene is not None else scene_path()
        if not path.is_file():
            raise FileNotFoundError(f"{path}: scene file not found (field 'scene')")
        if not 0.5 <= distance <= 5.0:
            raise PepperSimError(f"field 'distance': {distance!r} m is outside 0.5..5")
        spec = mujoco.MjSpec.from_file(str(path))
        cam_pos, cam_rot = camera_frame(spec, camera)
        if abs(cam_rot[2, 1]) < 0.9:
            raise PepperSimError(f"{path}: field 'camera': {camera!r} is not upright "
                                 f"(up vector {cam_rot[:, 1].round(2)})")
        neck, quat = human_placement(cam_pos, cam_rot, distance)
        skeleton.add_human(spec.worldbody, neck, quat)
        self.model = spec.compile()
        self.camera = camera
        self.width, self.height = int(width), int(height)
        self._flat_lighting()
        self.data = mujoco.MjData(self.model)
        _home_pose(self.model, self.data)
        self._qadr = np.array([self.model.jnt_qposadr[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, j)]
                               for j in skeleton.JOINTS])
        self.renderer = make_renderer(self.model, self.width, self.height)
        flags = self.renderer.scene.flags
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION,
                     mujoco.mjtRndFlag.mjRND_SKYBOX, mujoco.mjtRndFlag.mjRND_HAZE, mujoco.mjtRndFlag.mjRND_FOG):
            flags[flag] = 0
        self._cam = camera_id(self.model, camera)

    def _flat_lighting(self) -> None:
        m = self.model
        m.light_active[:] = 0
        m.vis.headlight.active = 1
        m.vis.headlight.ambient[:] = 1.0
        m.vis.headlight.diffuse[:] = 0.0
        m.vis.headlight.specular[:] = 0.0
        m.vis.quality.offsamples = 0
        m.vis.quality.shadowsize = 0
        m.vis.global_.offwidth, m.vis.global_.offheight = self.width, self.height  # small offscreen buffer
        for plane in np.flatnonzero(m.geom_type == mujoco.mjtGeom.mjGEOM_PLANE):  # cheap floor: untextured, coarse
            m.geom_size[plane, 2] = FLOOR_GRID
            mat = m.geom_matid[plane]
            if mat >= 0:
                m.mat_texid[mat] = -1
                m.mat_rgba[mat] = FLOOR_RGBA
        m.mat_emission[:] = 0.0
        m.mat_specular[:] = 0.0
        m.mat_reflectance[:] = 0.0

    def render(self, qpos: np.ndarray) -> np.ndarray:
        """(T, 6) figure joint positions (`skeleton.JOINTS`) -> (T, H, W, 3) uint8 RGB frames."""
        qpos = np.asarray(qpos, dtype=np.float64)
        frames = np.empty((len(qpos), self.height, self.width, 3), dtype=np.uint8)
        for i, q in enumerate(qpos):
            self.data.qpos[self._qadr] = q
            mujoco.mj_kinematics(self.model, self.data)
            mujoco.mj_camlight(self.model, self.data)
            self.renderer.update_scene(self.data, camera=self._cam)
            self.renderer.render(out=frames[i])
        return frames

    def close(self) -> None:
        """Free the renderer's GL context."""
        self.renderer.close()
