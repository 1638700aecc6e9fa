"""The safety filter: NaN/inf rejected, positions clamped with a margin, velocities limited, reports honest."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pepper_sim.errors import PepperSimError
from pepper_sim.robot.joints import ARM_JOINTS, limit_arrays
from pepper_sim.sim.safety import SafetyFilter, SafetyLimits, SafetyReport, summarize_reports

LIMITS = SafetyLimits.from_urdf()
FILTER = SafetyFilter(LIMITS)
DT = 0.1


def test_limits_come_from_the_urdf() -> None:
    urdf = limit_arrays(ARM_JOINTS)
    for name in ("lower", "upper", "velocity", "effort"):
        np.testing.assert_array_equal(getattr(LIMITS, name), urdf[name])
    assert LIMITS.joints == ARM_JOINTS


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_commands_are_rejected_naming_frame_and_joint(bad: float) -> None:
    targets = np.zeros((5, 10))
    targets[3, 6] = bad
    with pytest.raises(PepperSimError, match=r"frame 3, joint RShoulderRoll"):
        FILTER.filter(targets, np.zeros(10), DT)


@pytest.mark.parametrize("shape", [(5, 9), (10,), (0, 10)])
def test_wrong_shapes_are_rejected(shape: tuple[int, ...]) -> None:
    with pytest.raises(PepperSimError, match="shape"):
        FILTER.filter(np.zeros(shape), np.zeros(10), DT)


def test_bad_dt_is_rejected() -> None:
    with pytest.raises(PepperSimError, match="'dt'"):
        FILTER.filter(np.zeros((2, 10)), np.zeros(10), 0.0)


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, (12, 10), elements=st.floats(-6.0, 6.0)),
       arrays(np.float64, (10,), elements=st.floats(-3.0, 3.0)))
def test_every_command_is_in_range_and_within_the_velocity_limit(targets: np.ndarray, start: np.ndarray) -> None:
    out = FILTER.filter(targets, start, DT)
    assert np.all(out.commanded >= LIMITS.low - 1e-12) and np.all(out.commanded <= LIMITS.high + 1e-12)
    previous = np.vstack([np.clip(start, LIMITS.low, LIMITS.high), out.commanded[:-1]])
    assert np.all(np.abs(out.commanded - previous) <= LIMITS.velocity * DT + 1e-9)
    outside = ((targets < LIMITS.lower) | (targets > LIMITS.upper)).sum(axis=0)
    np.testing.assert_array_equal(out.clamped_frames, outside)


def test_in_range_slow_commands_pass_unchanged() -> None:
    t = np.linspace(0, 1, 20)[:, None]
    targets = (LIMITS.lower + LIMITS.upper) / 2 + 0.2 * np.sin(2 * np.pi * t) * (LIMITS.upper - LIMITS.lower) / 2
    out = FILTER.filter(targets, targets[0], DT)
    np.testing.assert_array_equal(out.commanded, targets)
    assert not out.clamped_frames.any() and not out.velocity_limited_frames.any()
    assert out.peak_velocity_ratio < 1


def test_velocity_limiter_reaches_a_far_target_in_the_fewest_frames() -> None:
    start = np.clip(np.zeros(10), LIMITS.low, LIMITS.high)
    goal = start.copy()
    goal[0] = 2.0  # LShoulderPitch: 2 rad at 7.34 rad/s takes 3 frames of 0.1 s
    out = FILTER.filter(np.repeat(goal[None], 5, axis=0), start, DT)
    np.testing.assert_allclose(out.commanded[:, 0], [0.733998, 1.467996, 2.0, 2.0, 2.0])
    assert out.velocity_limited_frames[0] == 2
    assert out.peak_velocity_ratio == pytest.approx(2.0 / (7.33998 * DT))


def test_margin_keeps_commands_off_the_limits() -> None:
    out = FILTER.filter(np.repeat(LIMITS.upper[None] + 1.0, 40, axis=0), LIMITS.high, DT)
    np.testing.assert_allclose(out.commanded[-1], LIMITS.upper - LIMITS.margin)
    assert (out.clamped_frames == 40).all()


def test_limits_validate_their_fields() -> None:
    with pytest.raises(PepperSimError, match=r"SafetyLimits\.velocity: \[0\.0\] is invalid \(must be .* > 0\)"):
        SafetyLimits(("a",), [0.0], [1.0], [0.0], [1.0])
    with pytest.raises(PepperSimError, match=r"SafetyLimits\.upper: .* \(the range of a, \[0\.0, 0\.001\], must be"):
        SafetyLimits(("a",), [0.0], [0.001], [1.0], [1.0])
    with pytest.raises(PepperSimError, match=r"^SafetyLimits\.lower: .* is invalid \(must hold 2 values"):
        SafetyLimits(("a", "b"), [0.0], [1.0], [1.0], [1.0])
    with pytest.raises(PepperSimError, match="not found"):
        SafetyLimits.from_urdf(joints=("NoSuchJoint",))


def _report(**changes) -> SafetyReport:
    fields = dict(clamped_frames=dict.fromkeys(ARM_JOINTS, 0), velocity_limited_frames=dict.fromkeys(ARM_JOINTS, 0),
                  peak_velocity_ratio=0.5, peak_force_ratio=0.5, self_collisions=0)
    fields.update(changes)
    return SafetyReport(**fields)


def test_verdict_is_safe_only_when_nothing_changed_and_nothing_touched() -> None:
    assert _report().safe
    assert not _report(clamped_frames={**dict.fromkeys(ARM_JOINTS, 0), "LElbowRoll": 1}).safe
    assert not _report(velocity_limited_frames={**dict.fromkeys(ARM_JOINTS, 0), "LShoulderPitch": 2}).safe
    assert _report(peak_force_ratio=1.0).safe  # effort saturation is reported, not a violation
    assert _report(peak_force_ratio=1.0).to_dict()["peak_force_ratio"] == 1.0
    assert not _report(self_collisions=1).safe
    d = _report(self_collisions=3).to_dict()
    assert set(d) >= {"safe", "clamped_frames", "peak_velocity_ratio", "peak_force_ratio", "self_collisions"}
    assert d["safe"] is False and d["self_collisions"] == 3


def test_summary_totals() -> None:
    reports = [_report(), _report(self_collisions=2, clamped_frames={**dict.fromkeys(ARM_JOINTS, 0), "RElbowRoll": 4})]
    s = summarize_reports(reports)
    assert s["safe_fraction"] == 0.5 and s["clamped_frames"]["RElbowRoll"] == 4
    assert s["actions_with_self_collision"] == 1 and s["self_collision_frames"] == 2
    assert s["actions_clamped"] == 1 and s["actions_velocity_limited"] == 0 and s["actions_at_effort_limit"] == 0
