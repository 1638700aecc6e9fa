"""The simulator: servo quality, settling, the safety layer in the loop, self-collisions, the real dataset."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pepper_sim.errors import PepperSimError
from pepper_sim.files.importers import load_icdl2022
from pepper_sim.files.motion_file import Motions
from pepper_sim.retarget.frontal import arm_up_from_majority, planar_range_deg, planar_to_joints
from pepper_sim.robot.joints import ARM_JOINTS
from pepper_sim.sim.execute import execute_motions, execute_planar
from pepper_sim.sim.safety import summarize_reports
from pepper_sim.sim.simulator import LeadIn, PepperSimulator

IDX = {n: i for i, n in enumerate(ARM_JOINTS)}


@pytest.fixture(scope="module")
def sim() -> PepperSimulator:
    return PepperSimulator()


@pytest.fixture(scope="module")
def train(icdl_dir) -> Motions:
    return load_icdl2022(icdl_dir).where(split="train")


def smooth(planar: np.ndarray) -> np.ndarray:
    """[1, 2, 1] / 4 over time: removes OpenPose's frame-to-frame jitter (faster than the motors can follow)."""
    padded = np.pad(planar, ((1, 1), (0, 0)), mode="edge")
    return 0.25 * padded[:-2] + 0.5 * padded[1:-1] + 0.25 * padded[2:]


def in_limit_demo(train: Motions, label: str, sim: PepperSimulator) -> tuple[np.ndarray, np.ndarray]:
    """The first training demo of ``label``, clipped to the reachable box and smoothed; its class flags."""
    i = int(np.flatnonzero(train.labels == label)[0])
    box = planar_range_deg(sim.filter.limits.low, sim.filter.limits.high)
    return smooth(np.clip(train.sequence(i), box[:, 0], box[:, 1])), arm_up_from_majority(train)[label]


@pytest.mark.parametrize("label", ["wave", "dance", "fly"])
def test_servo_tracks_a_real_in_limit_motion_within_3_degrees(sim: PepperSimulator, train: Motions,
                                                              label: str) -> None:
    planar, flags = in_limit_demo(train, label, sim)
    assert len(planar) / train.fps >= 2.7  # about 3 s
    result = execute_planar(planar, flags, fps=train.fps, sim=sim)
    assert result.tracking_rms_deg.shape == (10,)
    assert result.tracking_rms_deg.max() <= 3.0, dict(zip(ARM_JOINTS, result.tracking_rms_deg.round(2), strict=True))
    assert not any(result.safety.clamped_frames.values())  # in limits: nothing clamped
    # what the robot shows, measured from the simulated sites, follows the demonstration
    assert np.sqrt(((result.planar_deg - planar) ** 2).mean(axis=0)).max() <= 3.0


def _oscillations(deviation_deg: np.ndarray, floor: float = 0.05) -> int:
    """Most sign changes of any joint's deviation, ignoring values within ``floor`` degrees."""
    worst = 0
    for x in deviation_deg.T:
        signs = np.sign(x[np.abs(x) > floor])
        worst = max(worst, int((np.diff(signs) != 0).sum()))
    return worst


def test_a_small_step_settles_at_home_without_oscillation(sim: PepperSimulator) -> None:
    sim.reset()
    home = sim.home_rad
    step = np.radians(3.0) * np.array([1, 1, 1, -1, 1, 1, -1, 1, 1, 1])
    sim.data.qpos[sim.arm_qpos] = home + step
    mujoco.mj_forward(sim.model, sim.data)
    result = sim.run(np.repeat(home[None], 100, axis=0), fps=100.0)  # 1 s holding home
    deviation = np.degrees(result.qpos[:, sim.arm_qpos] - home)
    assert _oscillations(deviation) == 0
    overshoot = -(deviation * np.sign(step)).max(axis=0)
    assert overshoot.max() < 0.3  # below 10 % of the 3 deg step
    assert np.abs(deviation[int(0.3 / result.step_dt):]).max() < 0.3  # settled within 0.3 s
    assert np.abs(deviation[-1]).max() < 0.1


def test_after_a_wave_the_arm_returns_home_and_holds_still(sim: PepperSimulator, train: Motions) -> None:
    planar, flags = in_limit_demo(train, "wave", sim)
    sim.replay(planar_to_joints(planar, flags, fps=train.fps))
    home = sim.home_rad
    back = sim.lead_in(home)
    result = sim.run(np.vstack([back, np.repeat(home[None], 100, axis=0)]), fps=100.0)
    holding = np.degrees(result.qpos[round(len(back) / 100.0 / result.step_dt):, sim.arm_qpos] - home)
    assert _oscillations(holding) == 0
    assert np.abs(holding).max() < 0.5 and np.abs(holding[-1]).max() < 0.1


def test_the_lead_in_to_a_raised_arm_stays_within_the_motors(sim: PepperSimulator) -> None:
    sim.reset()
    raised = planar_to_joints(np.array([[80.0, -70.0, -20.0, 10.0]]), np.array([True, False]))[0]  # pitch -pi/2
    lead = sim.lead_in(raised)
    result = sim.run(lead, fps=100.0)
    assert result.safety.peak_force_ratio < 0.999 and result.safety.peak_velocity_ratio < 1.0
    assert result.safety.safe
    np.testing.assert_allclose(result.measured_rad[-1], raised, atol=np.radians(1.0))


def test_nan_never_reaches_the_motors(sim: PepperSimulator) -> None:
    sim.reset()
    before = (sim.data.time, sim.command_rad)
    targets = np.tile(sim.home_rad, (20, 1))
    targets[7, IDX["LElbowRoll"]] = np.nan
    with pytest.raises(PepperSimError, match="frame 7, joint LElbowRoll"):
        sim.run(targets)
    assert sim.data.time == before[0]
    np.testing.assert_array_equal(sim.command_rad, before[1])
    with pytest.raises(PepperSimError, match="non-finite value nan at frame 7, joint LElbowRoll"):
        sim.replay(targets)
    with pytest.raises(PepperSimError, match="non-finite value inf at frame 0, joint RShoulderRoll"):
        sim.set_targets({"RShoulderRoll": float("inf")})


def test_real_dataset_commands_reaching_the_motors_stay_in_limits(sim: PepperSimulator, train: Motions) -> None:
    """The raw demonstrations reach 180 deg at the elbows: planar retargeting's are clamped and counted, never sent."""
    results = execute_motions(train, sim=sim, method="planar")
    lim = sim.filter.limits
    for r in results:
        assert np.all(r.commanded_rad >= lim.low) and np.all(r.commanded_rad <= lim.high)
        steps = np.abs(np.diff(r.commanded_rad, axis=0))
        assert np.all(steps <= lim.velocity / r.fps + 1e-9)
        # the joints never leave their ranges by more than 1 deg (inertia against MuJoCo's soft limits), at the
        # frames and, as reported, at every physics step
        tol = np.radians(1.0)
        assert np.all(r.measured_rad >= lim.lower - tol) and np.all(r.measured_rad <= lim.upper + tol)
        assert max(r.safety.range_overshoot_deg.values()) <= 1.0
    summary = summarize_reports([r.safety for r in results])
    assert summary["actions"] == 60
    assert summary["clamped_frames"]["LElbowRoll"] > 0 and summary["clamped_frames"]["RElbowRoll"] > 0
    assert summary["safe_fraction"] < 1.0
    for r in results:
        reported = r.safety.clamped_frames
        assert reported["LElbowYaw"] == reported["RElbowYaw"] == 0  # the planar retargeting never asks for yaw


def test_3d_retargeting_of_the_real_demos_changes_nothing_and_touches_nothing(sim: PepperSimulator,
                                                                              train: Motions) -> None:
    """All 60 real training demonstrations, 3D retargeting: nothing clamped, nothing velocity-limited, no
    self-collision (MuJoCo's contacts, lead-in included), and the measured pictures pass the real intervals."""
    from evaluation.intervals import Intervals
    from pepper_sim.sim.execute import measured_motions

    results = execute_motions(train, sim=sim)
    for r in results:
        assert not any(r.safety.clamped_frames.values()) and not any(r.safety.velocity_limited_frames.values())
        assert r.safety.self_collisions == 0, r.safety.collision_pairs
        assert r.safety.max_clamp_deg == 0.0
    overshoot = summarize_reports([r.safety for r in results])["range_overshoot_deg"]
    assert set(overshoot) == set(ARM_JOINTS) and max(overshoot.values()) <= 0.5  # measured, every physics step
    measured = measured_motions(train, results, "executed")
    intervals = Intervals.fit(train.angles_deg, train.lengths, train.labels)
    for label in train.classes:
        shown = measured.where(label=label)
        assert intervals.sample_accuracy(label, shown.angles_deg, shown.lengths, "medium") >= 0.9, label


def test_self_collision_is_detected_and_named(sim: PepperSimulator) -> None:
    home = sim.home_rad
    into_torso = home.copy()
    into_torso[:5] = [0.48, 0.05, 0.91, -1.54, 0.94]  # left forearm folded across the front of the torso
    result = sim.replay(np.repeat(into_torso[None], 10, axis=0))
    assert result.safety.self_collisions > 0
    assert any(pair.startswith("LShoulder/") for pair in result.safety.collision_pairs)
    assert not result.safety.safe
    calm = sim.replay(np.repeat(home[None], 10, axis=0))
    assert calm.safety.self_collisions == 0 and calm.safety.collision_pairs == {}


def test_holding_home_is_safe(sim: PepperSimulator) -> None:
    result = sim.replay(np.repeat(sim.home_rad[None], 20, axis=0))
    assert result.safety.safe, result.safety.to_dict()
    assert result.tracking_max_deg.max() < 0.5


def test_same_input_same_numbers(sim: PepperSimulator) -> None:
    planar = np.array([[30.0, -40.0, -30.0, 40.0], [50.0, -60.0, -50.0, 60.0], [40.0, -20.0, -20.0, 10.0]] * 5)
    a = execute_planar(planar, np.array([True, False]), sim=sim)
    b = execute_planar(planar, np.array([True, False]), sim=PepperSimulator())
    np.testing.assert_array_equal(a.qpos, b.qpos)
    assert a.safety.to_dict() == b.safety.to_dict()


def test_batched_replay_gives_the_same_numbers_as_one_by_one(sim: PepperSimulator, train: Motions) -> None:
    trajectories = [planar_to_joints(train.sequence(i), train.arm_up[i, : train.lengths[i]]) for i in (0, 25, 50)]
    batch = sim.replay_many(trajectories, threads=2)
    for trajectory, batched in zip(trajectories, batch, strict=True):
        single = sim.replay(trajectory)
        np.testing.assert_array_equal(single.qpos, batched.qpos)
        np.testing.assert_array_equal(single.planar_deg, batched.planar_deg)
        assert single.safety == batched.safety


def test_a_ramp_is_followed_without_lag(sim: PepperSimulator) -> None:
    """Velocity feed-forward: a shoulder roll opening at 1 rad/s is on its reference at every frame of the
    ramp; with the feed-forward off, the servo (which then damps the velocity itself) trails it by 2.5 deg."""
    j = IDX["LShoulderRoll"]
    targets = np.repeat(sim.home_rad[None], 20, axis=0)
    targets[:, j] += np.minimum(np.arange(1, 21) * 0.1, 1.0)  # 1 rad/s for 1 s, then hold
    result = sim.replay(targets, fps=10.0)
    error = np.abs(np.degrees(result.measured_rad - result.commanded_rad))[:, j]
    assert error[2:10].max() < 0.5, error.round(2)
    assert result.safety.safe and not any(result.safety.velocity_limited_frames.values())
    lag = (-sim.model.actuator_biasprm[sim.arm_actuators[j], 2] + sim.model.dof_damping[sim.arm_dofs[j]]) / (
        sim.model.actuator_gainprm[sim.arm_actuators[j], 0])
    assert np.degrees(lag) > 2.0  # the lag the feed-forward removes is real


def test_frames_are_reached_at_their_times(sim: PepperSimulator) -> None:
    targets = np.repeat(sim.home_rad[None], 7, axis=0)
    result = sim.replay(targets, fps=10.0)
    assert result.commanded_rad.shape == result.measured_rad.shape == (7, 10)
    assert result.planar_deg.shape == (7, 4) and result.arm_up.shape == (7, 2)
    assert result.duration == pytest.approx(result.lead_in_s + 0.7)
    assert len(result.qpos) == round(result.duration / result.step_dt) + 1
    no_lead = sim.replay(targets, fps=10.0, lead_in=False)
    assert no_lead.lead_in_s == 0.0 and no_lead.duration == pytest.approx(0.7)


def test_set_targets_by_name_then_step(sim: PepperSimulator) -> None:
    sim.reset()
    goal = sim.home_rad[IDX["RShoulderPitch"]] - 0.5  # arm half raised forwards
    sim.set_targets({"RShoulderPitch": goal})
    sim.step(round(0.5 / sim.timestep))  # the command ramps to the goal over 0.5 s ...
    sim.step(round(0.2 / sim.timestep))  # ... and the servo settles in 0.2 s
    assert sim.joint_rad[IDX["RShoulderPitch"]] == pytest.approx(goal, abs=np.radians(1.0))
    others = [i for i in range(10) if i != IDX["RShoulderPitch"]]
    np.testing.assert_allclose(sim.joint_rad[others], sim.home_rad[others], atol=np.radians(1.0))
    with pytest.raises(ValueError, match="unknown arm joint"):
        sim.set_targets({"Knee": 0.0})
    with pytest.raises(ValueError, match="'n'"):
        sim.step(0)


@pytest.mark.parametrize("field", ["speed", "min_s", "hold_s", "rate"])
def test_lead_in_config_is_validated(field: str) -> None:
    with pytest.raises(PepperSimError, match=rf"^LeadIn\.{field}: -1\.0 is invalid \(must be "):
        LeadIn(**{field: -1.0})


def test_missing_scene_is_named(tmp_path) -> None:
    with pytest.raises(FileNotFoundError, match="scene file not found"):
        PepperSimulator(tmp_path / "nope.xml")
