"""The hands: LHand / RHand position actuators driven through their own safety filter, measured back."""

from __future__ import annotations

import numpy as np
import pytest

from pepper_sim.errors import PepperSimError
from pepper_sim.retarget.frontal import retarget
from pepper_sim.robot.joints import HAND_CLOSED, HAND_OPEN, hand_targets
from pepper_sim.sim.safety import summarize_reports
from pepper_sim.sim.simulator import PepperSimulator


@pytest.fixture(scope="module")
def sim() -> PepperSimulator:
    return PepperSimulator()


@pytest.fixture(scope="module")
def arms() -> np.ndarray:
    return retarget(np.tile([60.0, -40.0, -60.0, 40.0], (20, 1)), None, 10.0, "frontal").joints


def test_hands_open_and_close_as_commanded(sim, arms) -> None:
    wanted = np.zeros((20, 2), bool)
    wanted[4:12, 0] = True
    wanted[10:, 1] = True
    result = sim.replay(arms, fps=10.0, hands=hand_targets(wanted))
    assert result.hand_open.shape == (20, 2)
    assert (result.hand_open == wanted).mean() >= 0.9  # the fingers follow within a frame
    assert result.safety.safe
    held = sim.replay(arms, fps=10.0)
    assert held.hand_open is None and held.hand_commanded is None
    np.testing.assert_allclose(held.measured_rad, result.measured_rad, atol=1e-3)  # the arms do not care
    many = sim.replay_many([arms, arms], fps=10.0, hands=[hand_targets(wanted), None])
    np.testing.assert_array_equal(many[0].hand_open, result.hand_open)
    assert many[1].hand_open is None


def test_hand_targets_pass_the_safety_layer(sim, arms) -> None:
    wild = np.full((20, 2), 5.0)  # far outside 0.02 .. 0.98
    result = sim.replay(arms, fps=10.0, hands=wild)
    assert result.hand_commanded.max() <= HAND_OPEN and result.hand_commanded.min() >= HAND_CLOSED
    # the clamping is reported like the arms': every frame of both hands, and the action is not safe
    assert result.safety.clamped_frames["LHand"] == 20 and result.safety.clamped_frames["RHand"] == 20
    assert not result.safety.safe
    summary = summarize_reports([result.safety, sim.replay(arms, fps=10.0).safety])
    assert summary["clamped_frames"]["LHand"] == 20 and summary["actions_clamped"] == 1
    fine = sim.replay(arms, fps=10.0, hands=hand_targets(np.ones((20, 2), bool))).safety
    assert fine.clamped_frames["LHand"] == 0 and fine.safe
    bad = hand_targets(np.ones((20, 2), bool))
    bad[3, 1] = np.nan
    with pytest.raises(PepperSimError, match="non-finite"):
        sim.replay(arms, fps=10.0, hands=bad)
    with pytest.raises(PepperSimError, match="hands"):
        sim.replay(arms, fps=10.0, hands=np.full((5, 2), 0.5))
