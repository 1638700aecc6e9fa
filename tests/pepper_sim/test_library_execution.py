"""The library's hardest gestures performed by the robot: around the body, forearms across it, arms overhead.

Shipped specs, the demonstrator's ground truth, the 3D retargeting and the real MuJoCo model.
"""

from __future__ import annotations

from itertools import pairwise

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pepper_sim.demonstrator.generator import generate
from pepper_sim.demonstrator.spec import load_specs
from pepper_sim.files.motion_file import FPS
from pepper_sim.files.pose_angles import picture_error_pct, picture_summary_pct
from pepper_sim.retarget.frontal import picture_deg, retarget
from pepper_sim.retarget.solve3d import clear_path, touching_frames
from pepper_sim.robot.joints import ARM_JOINTS, hand_targets
from pepper_sim.sim.safety import SafetyLimits
from pepper_sim.sim.simulator import PepperSimulator, ReplayResult

LIMITS = SafetyLimits.from_urdf()

SPECS = load_specs()
DEMOS = 6  # demonstrations of a class, seed 0


@pytest.fixture(scope="module")
def sim() -> PepperSimulator:
    return PepperSimulator()


def _performed(sim: PepperSimulator, label: str) -> tuple[list, list, list[ReplayResult]]:
    shown = [generate(SPECS[label], 0, i) for i in range(DEMOS)]
    solutions = [retarget(p.planar_deg, None, FPS, "frontal") for p in shown]
    results = sim.replay_many([s.joints for s in solutions], fps=FPS,
                              hands=[hand_targets(p.hand_open) for p in shown])
    return shown, solutions, results


def _lead_in_contacts(sim: PepperSimulator, result: ReplayResult) -> list[tuple[str, str]]:
    """Body pairs in contact (MuJoCo's collision detection) at any physics step of the lead-in."""
    m, d = sim.model, mujoco.MjData(sim.model)
    pairs = []
    for qpos in result.qpos[: round(result.lead_in_s / result.step_dt) + 1]:
        d.qpos[:] = qpos
        mujoco.mj_forward(m, d)
        pairs += [(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[c.geom1]),
                   mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[c.geom2])) for c in d.contact[:d.ncon]]
    return pairs


def test_the_lead_in_to_a_clap_goes_around_the_body(sim) -> None:
    _, solutions, results = _performed(sim, "clap")
    home = sim.home_rad
    s = np.linspace(0.0, 1.0, 24)[:, None]
    straight = [touching_frames(home + s * (q.joints[0] - home)).any() for q in solutions]
    assert any(straight)  # the straight way from home sweeps a forearm through the pelvis
    for solution, result in zip(solutions, results, strict=True):
        poses = clear_path(home, solution.joints[0])
        np.testing.assert_array_equal(poses[-1], solution.joints[0])
        corners = np.vstack([home, poses])
        assert not any(touching_frames(a + s * (b - a)).any() for a, b in pairwise(corners))
        assert _lead_in_contacts(sim, result) == []
        assert result.safety.safe and result.safety.collision_pairs == {}


@pytest.mark.parametrize("label", ["clap", "fold_arms"])
def test_forearms_across_the_body_are_shown_and_performed_safely(sim, label) -> None:
    shown, solutions, results = _performed(sim, label)
    retargeted = [picture_error_pct(p.planar_deg, picture_deg(s.joints, "frontal")[0]) for p, s in
                  zip(shown, solutions, strict=True)]
    executed = [picture_error_pct(p.planar_deg, r.frontal_deg) for p, r in zip(shown, results, strict=True)]
    assert picture_summary_pct(retargeted)["median_pct"] <= 5.0  # was 9 % (clap) and 40 % (fold_arms)
    assert picture_summary_pct(executed)["median_pct"] <= 5.0
    assert all(r.safety.safe for r in results), [r.safety.to_dict() for r in results if not r.safety.safe]


def test_arms_raised_overhead_go_forward_and_up_safely(sim) -> None:
    shown, solutions, results = _performed(sim, "arms_up")
    pitch = [ARM_JOINTS.index("LShoulderPitch"), ARM_JOINTS.index("RShoulderPitch")]
    for person, solution, result in zip(shown, solutions, results, strict=True):
        assert result.safety.safe, result.safety.to_dict()
        assert np.median(picture_error_pct(person.planar_deg, result.frontal_deg)) <= 5.0
        travel = np.abs(np.diff(np.degrees(solution.joints[:, pitch]), axis=0)).sum(axis=0)
        assert np.all(travel < 260.0)  # hanging (+90) to overhead (-90) without turning back and forth
        assert np.degrees(solution.joints[-1, pitch]).max() < -45.0  # ends with the arms up: pitched forward and up


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=10, max_size=10), st.floats(-0.5, 1.5))
def test_every_lead_in_stays_in_the_limits_and_ends_at_the_first_pose(sim, share, reach) -> None:
    goal = LIMITS.lower + np.asarray(share) * (LIMITS.upper - LIMITS.lower) * reach  # also beyond the ranges
    frames = sim.lead_in(goal, start=sim.home_rad)
    assert np.isfinite(frames).all()
    assert np.all(frames >= LIMITS.low) and np.all(frames <= LIMITS.high)
    np.testing.assert_array_equal(frames[-1], sim.filter.clamp(goal[None])[0][0])
    steps = np.abs(np.diff(np.vstack([sim.home_rad, frames]), axis=0)) * sim.lead.rate
    assert np.all(steps <= LIMITS.velocity)  # no leg of the way is faster than the motors
