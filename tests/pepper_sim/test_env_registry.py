"""Environments by name: ``gymnasium.make("PepperImitation-v0")`` and the suite-style ``load(domain, task)``."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils
from gymnasium.utils.env_checker import check_env

from pepper_sim.demonstrator import load_specs
from pepper_sim.envs import ALL_TASKS, GYM_ID, load
from pepper_sim.errors import PepperSimError
from pepper_sim.files.motion_file import Motions, write_motions
from pepper_sim.robot.joints import limit_arrays


class LoadedTaskConformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
    """dm_env's EnvironmentTestMixin on a task loaded by name."""

    def make_object_under_test(self):
        return load("pepper", "imitate_wave", seed=3)

    def make_action_sequence(self):
        spec = self.environment.action_spec()
        rng = np.random.default_rng(0)
        for _ in range(12):
            yield rng.uniform(spec.minimum, spec.maximum)


def test_every_shipped_class_is_a_task() -> None:
    assert tuple(("pepper", f"imitate_{label}") for label in load_specs()) == ALL_TASKS
    with pytest.raises(PepperSimError, match=r"'pepper'/'imitate_moonwalk'.*pepper/imitate_wave"):
        load("pepper", "imitate_moonwalk")


def test_make_without_arguments_passes_the_checker() -> None:
    env = gym.make(GYM_ID)
    assert env.spec.id == GYM_ID
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.close()


def test_make_by_module_path_imports_the_package_first() -> None:
    env = gym.make(f"pepper_sim.envs:{GYM_ID}", label="fly")
    assert env.unwrapped.task.reference.shape[1] == 10
    env.close()


def test_normalised_actions_map_onto_the_joint_ranges() -> None:
    env = gym.make(GYM_ID, label="dance", normalized_actions=True)
    assert np.all(env.action_space.low == -1.0) and np.all(env.action_space.high == 1.0)
    wrapper = env
    while not isinstance(wrapper, gym.wrappers.RescaleAction):
        wrapper = wrapper.env
    limits = limit_arrays()
    np.testing.assert_allclose(wrapper.action(-np.ones(10)), limits["lower"], atol=0.01)
    np.testing.assert_allclose(wrapper.action(np.ones(10)), limits["upper"], atol=0.01)
    np.testing.assert_allclose(wrapper.action(np.zeros(10)), (limits["lower"] + limits["upper"]) / 2, atol=0.01)
    env.reset(seed=0)
    _, reward, *_ = env.step(np.zeros(10))
    assert np.isfinite(reward)
    env.close()


def test_a_motion_file_sequence_is_imitated(tmp_path: Path) -> None:
    seqs = [np.linspace([20.0, -20.0, -20.0, 20.0], [50.0, -120.0, -40.0, 30.0], n).astype(np.float32)
            for n in (6, 9)]
    path = write_motions(tmp_path / "m.npz", Motions.from_sequences(seqs, ["wave", "fly"]))
    env = gym.make(GYM_ID, motion=str(path), index=1)
    assert env.unwrapped.task.reference.shape == (9, 10)
    env.close()
    with pytest.raises(ValueError, match="field 'index'"):
        gym.make(GYM_ID, motion=str(path), index=2)


def test_the_spec_bounds_every_episode_and_info_reports_the_tracking_error() -> None:
    from pepper_sim.files.motion_file import MAX_FRAMES
    from pepper_sim.robot.joints import ARM_JOINTS

    env = gym.make(GYM_ID, label="fly")
    assert env.spec.max_episode_steps == MAX_FRAMES  # the longest reference a motion file holds
    assert env.unwrapped.metadata["joint_names"] == ARM_JOINTS and len(ARM_JOINTS) == env.action_space.shape[0]
    obs, info = env.reset(seed=1)
    reference = env.unwrapped.task.reference
    assert info["joint_names"] == ARM_JOINTS
    np.testing.assert_allclose(info["tracking_error"], obs["position"] - reference[0])
    steps, truncated = 0, False
    while not truncated:
        obs, reward, terminated, truncated, info = env.step(reference[steps])
        steps += 1
        assert not terminated
        np.testing.assert_allclose(info["tracking_error"], obs["position"] - reference[steps - 1])
        assert info["tracking_rms"] == pytest.approx(-reward)
    assert steps == len(reference) < MAX_FRAMES  # the reference's end, not the time limit, ended it
    env.close()
