"""Environments loaded by name: a dm_control-style ``load(domain, task)`` and the Gymnasium id ``PepperImitation-v0``.

A task imitates one motion: a class of the built-in synthetic demonstrator (its ground-truth performance,
seeded, no rendering needed) or a sequence of a motion file. The planar motion becomes the joint
reference through the 3D retargeting (`planar_reference`). ``ALL_TASKS`` lists the built-in tasks, one
``imitate_<label>`` per shipped class spec. Importing `pepper_sim.envs` registers the Gymnasium id
(Gymnasium 1.x has no plugin discovery); ``gymnasium.make("pepper_sim.envs:PepperImitation-v0")`` imports it first.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import numpy as np
from dm_control.rl import control

from pepper_sim.demonstrator import load_specs
from pepper_sim.demonstrator.demonstrator import FPS
from pepper_sim.demonstrator.generator import generate
from pepper_sim.envs.gym_adapter import PepperImitationEnv
from pepper_sim.envs.imitation import make_environment, planar_reference
from pepper_sim.errors import PepperSimError
from pepper_sim.files.motion_file import read_motions
from pepper_sim.files.pose_angles import frontal_to_dataset
from pepper_sim.sim.execute import motion_flags

DOMAIN = "pepper"
GYM_ID = "PepperImitation-v0"
DEFAULT_LABEL = "wave"
_TASK_PREFIX = "imitate_"


ALL_TASKS: tuple[tuple[str, str], ...] = tuple((DOMAIN, f"{_TASK_PREFIX}{label}") for label in load_specs())


def reference_motion(label: str | None = None, motion: str | os.PathLike[str] | None = None, index: int = 0,
                     seed: int = 0) -> tuple[np.ndarray, np.ndarray | None, float]:
    """(planar (T, 4) deg, arm-up flags (T, 2) or None, fps) of a built-in class or of sequence ``index`` of a file."""
    if motion is not None:
        if label is not None:
            raise ValueError("give either 'label' (a built-in class) or 'motion' (a motion file), not both")
        motions = read_motions(motion)
        if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(motions):
            raise ValueError(f"{motion}: field 'index': {index!r} is not in 0..{len(motions) - 1}")
        return motions.sequence(index).astype(np.float64), motion_flags(motions, index), motions.fps
    specs = load_specs()
    label = DEFAULT_LABEL if label is None else label
    if label not in specs:
        raise PepperSimError(f"field 'label': {label!r} is not a built-in class (known: {', '.join(specs)})")
    performance = generate(specs[label], seed, 0)
    # the dataset's columns of the (frontal) ground truth, with its arm-up flags: the environments' reference
    return frontal_to_dataset(performance.planar_deg), performance.columns[:, 4:6] >= 50, float(FPS)


def load(domain: str, task: str, *, seed: int | None = None, camera: tuple[int, int] | None = None,
         motion_seed: int = 0) -> control.Environment:
    """The dm_control Environment of ``task`` (one of ``ALL_TASKS``); ``seed`` seeds its start-pose noise."""
    if (domain, task) not in ALL_TASKS:
        known = ", ".join(f"{d}/{t}" for d, t in ALL_TASKS)
        raise PepperSimError(f"unknown task {domain!r}/{task!r} (known: {known})")
    planar, flags, fps = reference_motion(task.removeprefix(_TASK_PREFIX), seed=motion_seed)
    return make_environment(planar_reference(planar, flags, fps=fps), fps=fps, camera=camera, seed=seed)


def make_gym_env(label: str | None = None, motion: str | os.PathLike[str] | None = None, index: int = 0,
                 motion_seed: int = 0, normalized_actions: bool = False, **kwargs: Any) -> gym.Env:
    """The Gymnasium env of a built-in class (default ``wave``) or of a motion file's sequence.

    ``normalized_actions`` maps actions in [-1, 1] linearly onto the joint ranges (Gymnasium's ``RescaleAction``).
    Other keyword arguments go to `PepperImitationEnv` (``render_mode``, ``camera``, ...).
    """
    planar, flags, fps = reference_motion(label, motion, index, motion_seed)
    env: gym.Env = PepperImitationEnv(planar_reference(planar, flags, fps=fps), fps=fps, **kwargs)
    if normalized_actions:
        env = gym.wrappers.RescaleAction(env, -1.0, 1.0)
    return env


def register_envs() -> None:
    """Register ``PepperImitation-v0`` with Gymnasium (done when `pepper_sim.envs` is imported)."""
    if GYM_ID not in gym.registry:
        gym.register(id=GYM_ID, entry_point="pepper_sim.envs.registry:make_gym_env", disable_env_checker=False)
