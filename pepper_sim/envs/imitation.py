"""dm_control ``rl.control.Environment`` + ``Task``: imitate a reference arm-joint trajectory.

- action: the 10 arm joint targets (rad), bounded by the joint ranges; each passes the safety
  layer (NaN/inf rejected with ``PepperSimError``, clamped, velocity-limited against the
  previous command over one control step) and is held for the control step;
- observation: ``position`` and ``velocity`` of the arm joints, ``reference`` (the frame to reach
  with this action) and, when ``camera`` is given, ``head_camera``, Pepper's CameraTop image;
- reward: minus the tracking error, the RMS over the joints (rad) of position - reference frame;
- one episode is one pass over the reference at its fps; the start pose is ``home`` plus a
  uniform perturbation of up to ``INIT_NOISE`` rad per joint drawn from the task's seeded ``random``.

``planar_reference`` turns a planar motion (dataset angles) into the reference the robot performs it
with: the 3D retargeting by default, inside the ranges and velocity limits at the episode's fps.
"""

from __future__ import annotations

import collections

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.rl import control
from dm_control.suite import base
from dm_env import specs

from pepper_sim.errors import PepperSimError
from pepper_sim.files.motion_file import FPS
from pepper_sim.retarget.frontal import planar_to_joints
from pepper_sim.retarget.methods import DEFAULT_METHOD
from pepper_sim.sim.simulator import PepperSimulator

INIT_NOISE = 0.02  # rad, half-width of the uniform start-pose perturbation
HEAD_CAMERA = "CameraTop"


class ImitationTask(base.Task):
    """Track ``reference_rad`` (T, 10) frame by frame at ``fps``."""

    def __init__(self, reference_rad: np.ndarray, sim: PepperSimulator, fps: float = FPS,
                 camera: tuple[int, int] | None = None, random: int | np.random.RandomState | None = None) -> None:
        super().__init__(random=random)
        self.sim = sim
        self.reference = sim.filter.check_finite(reference_rad)
        self.fps = float(fps)
        self.camera = camera  # (height, width) of the head-camera observation, or None
        self.clamped_frames = np.zeros(10, dtype=int)  # per joint, this episode
        self.velocity_limited_frames = np.zeros(10, dtype=int)
        self._command = sim.home_rad
        self._frame = 0

    @property
    def frames(self) -> int:
        """Reference length T (control steps per episode)."""
        return len(self.reference)

    def initialize_episode(self, physics: dm_mujoco.Physics) -> None:
        """Home, perturbed by the seeded random, at rest; commands at home."""
        sim = self.sim
        physics.reset(keyframe_id=sim.home_key)
        lim = sim.filter.limits
        start = np.clip(sim.home_rad + self.random.uniform(-INIT_NOISE, INIT_NOISE, 10), lim.low, lim.high)
        with physics.reset_context():
            physics.data.qpos[sim.arm_qpos] = start
            physics.data.qvel[:] = 0.0
            physics.data.ctrl[sim.arm_actuators] = sim.home_rad
        self._command = sim.home_rad
        self._frame = 0
        self.clamped_frames[:] = 0
        self.velocity_limited_frames[:] = 0

    def action_spec(self, physics: dm_mujoco.Physics) -> specs.BoundedArray:
        """Arm joint targets (rad) within the joint ranges."""
        lim = self.sim.filter.limits
        return specs.BoundedArray((10,), np.float64, lim.lower, lim.upper, name="arm_targets")

    def before_step(self, action: np.ndarray, physics: dm_mujoco.Physics) -> None:
        """Pass the action through the safety layer and send it to the arm actuators."""
        out = self.sim.filter.filter(np.asarray(action, dtype=np.float64)[None], start=self._command,
                                     dt=1.0 / self.fps)
        self.clamped_frames += out.clamped_frames
        self.velocity_limited_frames += out.velocity_limited_frames
        self._command = out.commanded[0]
        physics.data.ctrl[self.sim.arm_actuators] = self._command

    def after_step(self, physics: dm_mujoco.Physics) -> None:
        """Advance to the next reference frame."""
        self._frame += 1

    def _target(self, frame: int) -> np.ndarray:
        return self.reference[min(frame, self.frames - 1)]

    def get_observation(self, physics: dm_mujoco.Physics) -> collections.OrderedDict:
        """Joint positions and velocities, the reference frame to reach next, optionally the head camera."""
        obs = collections.OrderedDict(
            position=physics.data.qpos[self.sim.arm_qpos].copy(),
            velocity=physics.data.qvel[self.sim.arm_dofs].copy(),
            reference=self._target(self._frame).copy(),
        )
        if self.camera is not None:
            obs["head_camera"] = physics.render(*self.camera, camera_id=HEAD_CAMERA)
        return obs

    def observation_spec(self, physics: dm_mujoco.Physics) -> collections.OrderedDict:
        """Specs of ``get_observation``."""
        spec = collections.OrderedDict(
            position=specs.Array((10,), np.float64, name="position"),
            velocity=specs.Array((10,), np.float64, name="velocity"),
            reference=specs.Array((10,), np.float64, name="reference"),
        )
        if self.camera is not None:
            spec["head_camera"] = specs.Array((*self.camera, 3), np.uint8, name="head_camera")
        return spec

    def tracking_error(self, physics: dm_mujoco.Physics) -> np.ndarray:
        """(10,) position - the reference frame just commanded (rad); before the first step, - the first frame."""
        return physics.data.qpos[self.sim.arm_qpos] - self._target(max(self._frame - 1, 0))

    def get_reward(self, physics: dm_mujoco.Physics) -> float:
        """Minus the RMS (rad) over the joints of position - the frame just commanded."""
        return -float(np.sqrt(np.mean(self.tracking_error(physics) ** 2)))


def planar_reference(planar_deg: np.ndarray, arm_up: np.ndarray | None = None, fps: float = FPS,
                     method: str = DEFAULT_METHOD) -> np.ndarray:
    """(T, 4) planar degrees (flags (T, 2) or (2,) bool, None: free) -> (T, 10) reference joints by ``method``."""
    return planar_to_joints(planar_deg, arm_up, method=method, fps=fps)


def model_bytes(model: mujoco.MjModel) -> bytes:
    """The compiled model as MJB bytes (dm_control's ``Physics.from_model`` does not accept mujoco 4 models)."""
    buffer = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buffer)
    return buffer.tobytes()


def make_environment(reference_rad: np.ndarray, fps: float = FPS, camera: tuple[int, int] | None = None,
                     seed: int | None = 0, sim: PepperSimulator | None = None) -> control.Environment:
    """The dm_env environment for one reference trajectory (episode = T frames at ``fps``)."""
    sim = PepperSimulator() if sim is None else sim
    substeps = 1.0 / (float(fps) * sim.timestep) if fps > 0 else 0.0
    if not (substeps >= 1 and abs(substeps - round(substeps)) < 1e-6):
        raise PepperSimError(f"field 'fps': {fps!r} must divide the physics rate of {1 / sim.timestep:g} Hz")
    task = ImitationTask(reference_rad, sim, fps=fps, camera=camera, random=seed)
    physics = dm_mujoco.Physics.from_byte_string(model_bytes(sim.model))
    return control.Environment(physics, task, time_limit=task.frames / task.fps, control_timestep=1.0 / task.fps)
