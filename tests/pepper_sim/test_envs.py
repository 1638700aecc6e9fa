"""The imitation environments: dm_env's own conformance suite, Gymnasium's checker, and their behaviour."""

from __future__ import annotations

import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils
from gymnasium.utils.env_checker import check_env

from pepper_sim.envs import PepperImitationEnv, make_environment, planar_reference
from pepper_sim.errors import PepperSimError
from pepper_sim.sim.simulator import PepperSimulator

SIM = PepperSimulator()
T = 6
REFERENCE = planar_reference(np.linspace([20.0, -20.0, -20.0, 20.0], [50.0, -150.0, -40.0, 30.0], T))


class DmEnvConformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
    """dm_env's EnvironmentTestMixin, over several episodes."""

    def make_object_under_test(self):
        return make_environment(REFERENCE, fps=10.0, seed=3, sim=SIM)

    def make_action_sequence(self):
        spec = self.environment.action_spec()
        rng = np.random.default_rng(0)
        for _ in range(3 * T + 2):  # crosses episode boundaries (LAST -> FIRST)
            yield rng.uniform(spec.minimum, spec.maximum)


class DmEnvConformanceWithCamera(DmEnvConformance):
    """The same suite with the head-camera observation."""

    def make_object_under_test(self):
        return make_environment(REFERENCE, fps=10.0, camera=(12, 16), seed=3, sim=SIM)

    def make_action_sequence(self):
        yield from list(super().make_action_sequence())[:T + 1]


def test_gymnasium_checker_passes() -> None:
    check_env(PepperImitationEnv(REFERENCE, sim=SIM), skip_render_check=True)
    check_env(PepperImitationEnv(REFERENCE, camera=(12, 16), render_mode="rgb_array", render_size=(24, 32), sim=SIM))


def _episode_return(env, policy) -> float:
    ts = env.reset()
    total = 0.0
    while not ts.last():
        ts = env.step(policy(ts.observation))
        total += ts.reward
    return total


def test_following_the_reference_earns_more_than_standing_still() -> None:
    env = make_environment(REFERENCE, seed=0, sim=SIM)
    follow = _episode_return(env, lambda obs: obs["reference"])
    still = _episode_return(env, lambda obs: SIM.home_rad)
    assert follow > still
    assert all(r <= 0.0 for r in [follow, still])


def test_episode_length_and_observations() -> None:
    env = make_environment(REFERENCE, camera=(12, 16), seed=0, sim=SIM)
    ts = env.reset()
    assert ts.observation["head_camera"].shape == (12, 16, 3)
    np.testing.assert_array_equal(ts.observation["reference"], REFERENCE[0])
    steps = 0
    while not ts.last():
        ts = env.step(ts.observation["reference"])
        steps += 1
    assert steps == T and ts.discount == 1.0


@pytest.mark.parametrize("fps", [5.0, 10.0, 25.0])
def test_one_episode_is_one_pass_over_the_reference(fps: float) -> None:
    for frames in (3, 31):
        env = make_environment(np.tile(SIM.home_rad, (frames, 1)), fps=fps, sim=SIM)
        ts, steps = env.reset(), 0
        while not ts.last():
            ts, steps = env.step(SIM.home_rad), steps + 1
        assert steps == frames


def test_frame_rates_that_do_not_divide_the_physics_rate_are_refused() -> None:
    with pytest.raises(ValueError, match="'fps'"):
        make_environment(REFERENCE, fps=30.0, sim=SIM)


def test_seeded_start_is_reproducible_and_seed_dependent() -> None:
    def start(seed: int) -> np.ndarray:
        return make_environment(REFERENCE, seed=seed, sim=SIM).reset().observation["position"]

    np.testing.assert_array_equal(start(7), start(7))
    assert not np.array_equal(start(7), start(8))
    np.testing.assert_allclose(start(7), SIM.home_rad, atol=0.021)


def test_actions_pass_the_safety_layer() -> None:
    env = make_environment(REFERENCE, seed=0, sim=SIM)
    env.reset()
    bad = SIM.home_rad.copy()
    bad[3] = np.nan
    with pytest.raises(PepperSimError, match="LElbowRoll"):
        env.step(bad)
    env.reset()
    far = SIM.home_rad.copy()
    far[0] = -2.0  # LShoulderPitch from +1.57: more than one step of 0.73 rad at 10 fps
    env.step(far)
    assert env.task.velocity_limited_frames[0] == 1
    np.testing.assert_allclose(env.physics.data.ctrl[SIM.arm_actuators[0]], SIM.home_rad[0] - 0.733998)


def test_gym_render_and_seeding() -> None:
    env = PepperImitationEnv(REFERENCE, render_mode="rgb_array", render_size=(24, 32), sim=SIM)
    a, _ = env.reset(seed=5)
    b, _ = env.reset(seed=5)
    np.testing.assert_array_equal(a["position"], b["position"])
    assert env.render().shape == (24, 32, 3)
    _, reward, terminated, truncated, info = env.step(REFERENCE[0])
    assert reward <= 0 and not terminated and not truncated and info["clamped_frames"].sum() == 0
    with pytest.raises(ValueError, match="render_mode"):
        PepperImitationEnv(REFERENCE, render_mode="human", sim=SIM)


def test_the_reference_of_a_planar_motion_shows_it_and_needs_no_clamping() -> None:
    """planar_reference: 3D retargeting, so the reference shows the 150 deg bend the planar one cannot, within
    the ranges (replayed as actions nothing is clamped) and, from frame to frame, the velocity limits (the episode
    itself starts at home, so only its first steps may be shortened)."""
    from pepper_sim.retarget.frontal import picture_deg

    planar = np.linspace([20.0, -20.0, -20.0, 20.0], [50.0, -150.0, -40.0, 30.0], T)
    np.testing.assert_allclose(picture_deg(REFERENCE)[0], planar, atol=1e-6)
    env = make_environment(REFERENCE, seed=0, sim=SIM)
    env.reset()
    for frame in REFERENCE:
        env.step(frame)
    assert not env.task.clamped_frames.any()
    assert np.all(np.abs(np.diff(REFERENCE, axis=0)) <= SIM.filter.limits.velocity / 10.0)
