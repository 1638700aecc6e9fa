"""Gymnasium adapter of the dm_env imitation environment (``gymnasium.utils.env_checker.check_env`` clean).

Observations are a ``Dict`` of the dm_env observations; the episode ends by truncation (time limit)
when the reference is exhausted. ``reset(seed=...)`` reseeds the task's start-pose perturbation.
The action and the ``position``, ``velocity`` and ``reference`` observations are indexed by the arm joints in
``metadata["joint_names"]`` (`ARM_JOINTS`); ``info`` carries them too, beside the tracking error.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from pepper_sim.envs.imitation import make_environment
from pepper_sim.errors import PepperSimError
from pepper_sim.files.motion_file import FPS
from pepper_sim.robot.joints import ARM_JOINTS
from pepper_sim.sim.render import CAMERAS
from pepper_sim.sim.simulator import PepperSimulator

POSITION_SLACK = 0.1  # rad allowed beyond a joint range in the position observation space
VELOCITY_BOUND = 100.0  # rad/s, bound of the velocity observation space (10x the fastest joint's limit)


class PepperImitationEnv(gym.Env):
    """Imitate a (T, 10) reference arm trajectory; ``render_mode="rgb_array"`` renders the front camera.

    ``info`` (reset and step): ``tracking_error`` (10,) position - the reference frame just commanded (rad; at reset
    the first frame), ``tracking_rms`` its RMS (minus the reward), ``joint_names`` and, after a step,
    ``clamped_frames`` (10,) the safety layer's clamped actions so far this episode.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10,
                                          "joint_names": ARM_JOINTS}

    def __init__(self, reference_rad: np.ndarray, fps: float = FPS, camera: tuple[int, int] | None = None,
                 render_mode: str | None = None, render_size: tuple[int, int] = (240, 320),
                 sim: PepperSimulator | None = None) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise PepperSimError(f"field 'render_mode': {render_mode!r} is not one of {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.render_size = render_size  # (height, width) of render()
        self.metadata = {**self.metadata, "render_fps": fps}
        self._env = make_environment(reference_rad, fps=fps, camera=camera, seed=None, sim=sim)
        lim = self._env.task.sim.filter.limits
        self.action_space = gym.spaces.Box(lim.lower, lim.upper, dtype=np.float64)
        reference = self._env.task.reference
        spaces: dict[str, gym.Space] = {  # MuJoCo's soft limits let a joint pass its range by under 0.1 rad
            "position": gym.spaces.Box(lim.lower - POSITION_SLACK, lim.upper + POSITION_SLACK, dtype=np.float64),
            "velocity": gym.spaces.Box(-VELOCITY_BOUND, VELOCITY_BOUND, (10,), dtype=np.float64),
            "reference": gym.spaces.Box(np.minimum(reference.min(axis=0), lim.lower),
                                        np.maximum(reference.max(axis=0), lim.upper), dtype=np.float64),
        }
        if camera is not None:
            spaces["head_camera"] = gym.spaces.Box(0, 255, (*camera, 3), dtype=np.uint8)
        self.observation_space = gym.spaces.Dict(spaces)

    @property
    def task(self):
        """The underlying ``ImitationTask`` (safety counters, reference)."""
        return self._env.task

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode; ``seed`` reseeds the start-pose perturbation."""
        super().reset(seed=seed)
        if seed is not None:
            self._env.task.random.seed(seed)
        return dict(self._env.reset().observation), self._info()

    def step(self, action: np.ndarray):
        """Apply one action (one reference frame)."""
        ts = self._env.step(np.asarray(action, dtype=np.float64))
        info = {**self._info(), "clamped_frames": self.task.clamped_frames.copy()}
        return dict(ts.observation), float(ts.reward), False, bool(ts.last()), info

    def _info(self) -> dict[str, Any]:
        error = self.task.tracking_error(self._env.physics)
        return {"tracking_error": error, "tracking_rms": float(np.sqrt(np.mean(error**2))), "joint_names": ARM_JOINTS}

    def render(self) -> np.ndarray | None:
        """The front camera image (``rgb_array`` mode)."""
        if self.render_mode != "rgb_array":
            return None
        return self._env.physics.render(*self.render_size, camera_id=CAMERAS["front"])

    def close(self) -> None:
        """Release the physics."""
        self._env.close()
