"""Reinforcement-learning environments: "imitate this reference motion" as dm_env and as Gymnasium."""

from pepper_sim.envs.gym_adapter import PepperImitationEnv
from pepper_sim.envs.imitation import ImitationTask, make_environment

__all__ = ["ImitationTask", "PepperImitationEnv", "make_environment"]
