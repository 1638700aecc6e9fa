"""Reinforcement-learning environments: "imitate this reference motion" as dm_env and as Gymnasium.

Importing this package registers the Gymnasium id ``PepperImitation-v0``; ``load(domain, task)`` loads a
dm_control environment by name (``ALL_TASKS``).
"""

from pepper_sim.envs.gym_adapter import PepperImitationEnv
from pepper_sim.envs.imitation import ImitationTask, make_environment, planar_reference
from pepper_sim.envs.registry import ALL_TASKS, GYM_ID, load, make_gym_env, register_envs, tasks

register_envs()

__all__ = ["ALL_TASKS", "GYM_ID", "ImitationTask", "PepperImitationEnv", "load", "make_environment", "make_gym_env",
           "planar_reference", "register_envs", "tasks"]
