"""Environments loaded by name: a dm_control-style ``load(domain, task)`` and the Gymnasium id ``PepperImitation-v0``.

A task imitates one motion: a class of the synthetic demonstrator (its ground-truth performance, seeded, no
rendering needed; ``specs=DIR`` adds a folder of the user's class specs to the shipped ones) or a sequence of
a motion file. The planar motion becomes the joint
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
from pepper_sim.demonstrator.generator import generate
from pepper_sim.envs.gym_adapter import PepperImitationEnv
from pepper_sim.envs.imitation import make_environment, planar_reference
from pepper_sim.errors import PepperSimError
from pepper_sim.files.motion_file import FPS, MAX_FRAMES, read_motions
from pepper_sim.files.pose_angles import frontal_to_dataset
from pepper_sim.sim.execute import motion_flags

DOMAIN = "pepper"
GYM_ID = "PepperImitation-v0"
DEFAULT_LABEL = "wave"
_TASK_PREFIX = "imitate_"


ALL_TASKS: tuple[tuple[str, str], ...] = tuple((DOMAIN, f"{_TASK_PREFIX}{label}") for label in load_specs())


def reference_motion(label: str | None = None, motion: str | os.PathLike[str] | None = None, index: int = 0,
                     seed: int = 0, specs: str | os.PathLike[str] | None = None,
                     ) -> tuple[np.ndarray, np.ndarray | None, float]:
    """(planar (T, 4) deg, arm-up flags (T, 2) or None, fps) of a demonstrator class (the shipped specs and those of
    the folder ``specs``) or of sequence ``index`` of a file."""
    if motion is not None:
        if label is not None or specs is not None:
            raise PepperSimError("give either 'label' (a demonstrator class, 'specs' adds your own) or 'motion' "
                                 "(a motion file), not both")
        motions = read_motions(motion)
        if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(motions):
            raise PepperSimError(f"{motion}: field 'index': {index!r} is not in 0..{len(motions) - 1}")
        return motions.sequence(index).astype(np.float64), motion_flags(motions, index), motions.fps
    known = load_specs(specs)
    label = DEFAULT_LABEL if label is None else label
    if label not in known:
        raise PepperSimError(f"field 'label': {label!r} is not a class of the demonstrator (known: {', '.join(known)}"
                             f"{'' if specs is not None else '; specs=DIR adds your own'})")
    performance = generate(known[label], seed, 0)
    # the dataset's columns of the (frontal) ground truth, with its arm-up flags: the environments' reference
    return frontal_to_dataset(performance.planar_deg), performance.columns[:, 4:6] >= 50, float(FPS)


def tasks(specs: str | os.PathLike[str] | None = None) -> tuple[tuple[str, str], ...]:
    """``(domain, task)`` of every class: the shipped ones (`ALL_TASKS`) and those of the folder ``specs``."""
    return ALL_TASKS if specs is None else tuple((DOMAIN, f"{_TASK_PREFIX}{label}") for label in load_specs(specs))


def load(domain: str, task: str, *, seed: int | None = None, camera: tuple[int, int] | None = None,
         motion_seed: int = 0, specs: str | os.PathLike[str] | None = None) -> control.Environment:
    """The dm_control Environment of ``task`` (one of `tasks`, ``specs``: a folder of the user's class specs);
    ``seed`` seeds its start-pose noise."""
    known = tasks(specs)
    if (domain, task) not in known:
        names = ", ".join(f"{d}/{t}" for d, t in known)
        raise PepperSimError(f"field 'task': {domain!r}/{task!r} is unknown (known: {names})")
    planar, flags, fps = reference_motion(task.removeprefix(_TASK_PREFIX), seed=motion_seed, specs=specs)
    return make_environment(planar_reference(planar, flags, fps=fps), fps=fps, camera=camera, seed=seed)


def make_gym_env(label: str | None = None, motion: str | os.PathLike[str] | None = None, index: int = 0,
                 motion_seed: int = 0, normalized_actions: bool = False,
                 specs: str | os.PathLike[str] | None = None, **kwargs: Any) -> gym.Env:
    """The Gymnasium env of a demonstrator class (default ``wave``; ``specs``: a folder of the user's class specs,
    added to the shipped ones) or of a motion file's sequence.

    ``normalized_actions`` maps actions in [-1, 1] linearly onto the joint ranges (Gymnasium's ``RescaleAction``).
    Other keyword arguments go to `PepperImitationEnv` (``render_mode``, ``camera``, ...).
    """
    planar, flags, fps = reference_motion(label, motion, index, motion_seed, specs)
    env: gym.Env = PepperImitationEnv(planar_reference(planar, flags, fps=fps), fps=fps, **kwargs)
    if normalized_actions:
        env = gym.wrappers.RescaleAction(env, -1.0, 1.0)
    return env


def register_envs() -> None:
    """Register ``PepperImitation-v0`` with Gymnasium (done when `pepper_sim.envs` is imported).

    An episode is one pass over its reference, which ends it (truncation); the registered ``max_episode_steps`` is
    the longest a motion file holds, so Gymnasium's ``TimeLimit`` never cuts an episode short.
    """
    if GYM_ID not in gym.registry:
        gym.register(id=GYM_ID, entry_point="pepper_sim.envs.registry:make_gym_env", disable_env_checker=False,
                     max_episode_steps=MAX_FRAMES)
