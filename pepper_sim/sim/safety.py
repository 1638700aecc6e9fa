"""The safety layer: every frame sent to the simulated motors passes ``SafetyFilter``.

- NaN or inf anywhere in a command raises ``PepperSimError``; nothing of it is sent.
- Positions are clamped into each joint's range shrunk by ``margin`` at both ends.
- The step from one commanded frame to the next is limited to ``velocity * dt`` (URDF limits);
  the simulator interpolates linearly between frames, so the commanded velocity never exceeds it.

``SafetyReport`` counts what had to change in one action: frames outside the position limits
before clamping (per joint), frames the velocity limiter shortened (per joint), the peak requested
velocity / limit, the peak actuator force / effort and the self-collision frames. The verdict
``safe`` holds only when the safety layer had to change nothing (no clamped or shortened frame) and
nothing touched. A motor at its effort limit is reported (``peak_force_ratio``, and
``actions_at_effort_limit`` in the summary) but is not a violation: the motor simply delivers its
rated torque (Pepper's shoulder rolls need 2.2 of their 2.666 N m just to hold a horizontal arm).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from pepper_sim.errors import PepperSimError
from pepper_sim.robot.joints import ARM_JOINTS, SAFETY_MARGIN_RAD, read_urdf_limits, urdf_path
from validation import NON_NEGATIVE, REQUIRED, Rule, Validated, checked

FORCE_SATURATION = 0.999  # peak force / effort at or above this counts as an actuator at its limit


def clip(x: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """``np.clip`` for finite arrays (the same numbers), without its Python-level argument handling: the
    replay calls it on small arrays, several times per action."""
    return np.minimum(np.maximum(x, low), high)


def _values(positive: bool) -> Rule:
    """A list or 1-D array of finite numbers (each > 0 if ``positive``), stored as a float64 array."""
    def test(v: Any) -> bool:
        try:
            a = np.asarray(v, dtype=np.float64)
        except (TypeError, ValueError):
            return False
        return a.ndim == 1 and bool(np.isfinite(a).all()) and not (positive and np.any(a <= 0))
    return Rule(test, f"must be a list of finite numbers{' > 0' if positive else ''}",
                lambda v: np.asarray(v, dtype=np.float64))


_NAMES = Rule(lambda v: isinstance(v, tuple | list) and len(v) > 0 and all(isinstance(n, str) for n in v),
              "must be a non-empty list of joint names", tuple)


@dataclass(frozen=True)
class SafetyLimits(Validated):
    """Per-joint limits the filter enforces (arrays in ``joints`` order)."""

    error = PepperSimError

    joints: tuple[str, ...] = checked(REQUIRED, _NAMES)  # joint names, the column order of every command
    lower: np.ndarray = checked(REQUIRED, _values(positive=False))  # rad, lower position limit (URDF)
    upper: np.ndarray = checked(REQUIRED, _values(positive=False))  # rad, upper position limit (URDF)
    velocity: np.ndarray = checked(REQUIRED, _values(positive=True))  # rad/s, velocity limit (URDF)
    effort: np.ndarray = checked(REQUIRED, _values(positive=True))  # N m, effort limit (URDF; actuator forcerange)
    margin: float = checked(SAFETY_MARGIN_RAD, NON_NEGATIVE)  # rad kept clear of each position limit by clamping

    def check(self) -> None:
        n = len(self.joints)
        for name in ("lower", "upper", "velocity", "effort"):
            self.require(getattr(self, name).shape == (n,), name, f"must hold {n} values, one per joint")
        narrow = self.upper - self.lower <= 2 * self.margin
        j = int(np.argmax(narrow))
        self.require(not narrow.any(), "upper", f"the range of {self.joints[j]}, [{self.lower[j]}, {self.upper[j]}], "
                                                f"must be wider than 2 * margin")

    @cached_property
    def low(self) -> np.ndarray:
        """Lowest position the filter sends (lower + margin)."""
        return self.lower + self.margin

    @cached_property
    def high(self) -> np.ndarray:
        """Highest position the filter sends (upper - margin)."""
        return self.upper - self.margin

    @classmethod
    def from_urdf(cls, path: str | Path | None = None, joints: tuple[str, ...] = ARM_JOINTS,
                  margin: float = SAFETY_MARGIN_RAD) -> SafetyLimits:
        """Range, velocity and effort of ``joints`` from a URDF's ``<limit>`` tags (default: ours)."""
        try:
            limits = read_urdf_limits(path)
        except (OSError, ET.ParseError) as exc:
            raise PepperSimError(f"{path}: cannot read URDF ({exc})") from exc
        missing = [n for n in joints if n not in limits]
        if missing:
            raise PepperSimError(f"{path or urdf_path()}: joint {missing[0]!r} or its <limit> not found")
        rows = np.array([[getattr(limits[n], k) for k in ("lower", "upper", "velocity", "effort")] for n in joints])
        return cls(tuple(joints), *rows.T, margin=margin)


@dataclass(frozen=True)
class FilteredCommand:
    """What the filter made of one action's frames."""

    commanded: np.ndarray  # (T, J) rad, what is sent to the motors
    clamped_frames: np.ndarray  # (J,) int, frames outside [lower, upper] before clamping
    velocity_limited_frames: np.ndarray  # (J,) int, frames whose step the velocity limiter shortened
    peak_velocity_ratio: float  # max over frames and joints of requested step / (velocity * dt)
    max_clamp: float = 0.0  # rad, the most that clamping moved any joint target


class SafetyFilter:
    """Reject non-finite commands, clamp positions, limit velocities."""

    def __init__(self, limits: SafetyLimits | None = None) -> None:
        self.limits = SafetyLimits.from_urdf() if limits is None else limits

    def check_finite(self, targets: np.ndarray) -> np.ndarray:
        """Return ``targets`` as float64 (T, J); raise PepperSimError on a wrong shape, NaN or inf."""
        q = np.asarray(targets, dtype=np.float64)
        n = len(self.limits.joints)
        if q.ndim != 2 or q.shape[1] != n or q.shape[0] == 0:
            raise PepperSimError(f"field 'targets_rad': shape must be (T, {n}) with T >= 1, got {q.shape}")
        if not np.isfinite(q).all():
            t, j = np.argwhere(~np.isfinite(q))[0]
            raise PepperSimError(f"field 'targets_rad': non-finite value {q[t, j]} at frame {t}, joint "
                                 f"{self.limits.joints[j]}; the action was not sent")
        return q

    def clamp(self, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Clamp (T, J) targets into [low, high]; returns (clamped, per-joint count of frames out of limits)."""
        return self._clamp(self.check_finite(targets))

    def _clamp(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lim = self.limits
        out_of_limits = (q < lim.lower) | (q > lim.upper)
        return clip(q, lim.low, lim.high), out_of_limits.sum(axis=0)

    def filter(self, targets: np.ndarray, start: np.ndarray, dt: float | np.ndarray) -> FilteredCommand:
        """Filter (T, J) frame targets that follow the position ``start`` (J,).

        ``dt`` is the time (s) from each frame's predecessor to it: one number or (T,) values.
        """
        q = self.check_finite(targets)
        clamped, out_of_limits = self._clamp(q)
        dts = np.asarray(dt, dtype=np.float64)
        if dts.shape != (len(q),):
            dts = np.broadcast_to(dts, (len(q),))
        if not (np.isfinite(dts).all() and (dts > 0).all()):
            raise PepperSimError(f"field 'dt': must be positive finite seconds, got {dt}")
        lim = self.limits
        first = clip(self.check_finite(np.asarray(start)[None])[0], lim.low, lim.high)
        max_step = lim.velocity * dts[:, None]
        steps = np.empty_like(clamped)  # |frame - previous frame|, from ``first``
        np.subtract(clamped[0], first, out=steps[0])
        np.subtract(clamped[1:], clamped[:-1], out=steps[1:])
        np.abs(steps, out=steps)
        ratio = steps / max_step
        # Frames are sent as they are except from a too-long step until the limiter has caught up with
        # the targets: only those frames take the sequential path.
        too_fast = steps > max_step
        too_long = np.flatnonzero(too_fast.any(axis=1)).tolist() if too_fast.any() else []
        commanded = clamped.copy() if too_long else clamped
        t = too_long[0] if too_long else len(clamped)
        while t < len(clamped):
            previous = first if t == 0 else commanded[t - 1]
            step = clamped[t] - previous
            ratio[t] = np.abs(step) / max_step[t]
            within = np.abs(step) <= max_step[t]
            commanded[t] = np.where(within, clamped[t], previous + np.minimum(np.maximum(step, -max_step[t]),
                                                                               max_step[t]))
            t += 1
            if within.all():  # caught up: sent as it is until the next too-long step
                t = next((k for k in too_long if k >= t), len(clamped))
        return FilteredCommand(
            commanded=commanded,
            clamped_frames=out_of_limits,
            velocity_limited_frames=(ratio > 1.0 + 1e-9).sum(axis=0),
            peak_velocity_ratio=float(ratio.max()),
            max_clamp=float(np.abs(clamped - q).max()),
        )


@dataclass(frozen=True)
class SafetyReport:
    """What the safety layer had to change in one action, and what touched."""

    clamped_frames: dict[str, int]  # joint -> frames outside its position limits before clamping (hands if driven)
    velocity_limited_frames: dict[str, int]  # joint -> frames the velocity limiter shortened
    peak_velocity_ratio: float  # requested step / allowed step, max over frames and joints
    peak_force_ratio: float  # |actuator force| / effort, max over physics steps and joints
    self_collisions: int  # frames (1/fps of the executed time) with an arm touching the body or other arm
    collision_pairs: dict[str, int] = field(default_factory=dict)  # "armroot/body" -> frames in contact
    max_clamp_deg: float = 0.0  # the most that clamping moved any joint target
    # joint -> deg the measured position went beyond the URDF range (MuJoCo's soft limits), max over physics steps
    range_overshoot_deg: dict[str, float] = field(default_factory=dict)

    @property
    def safe(self) -> bool:
        """True only when the safety layer changed nothing and nothing touched (effort saturation is reported)."""
        return (
            not any(self.clamped_frames.values())
            and not any(self.velocity_limited_frames.values())
            and self.self_collisions == 0
        )

    def to_dict(self) -> dict:
        """JSON-ready dict with the contract keys (plus the velocity-limited frames and contact pairs)."""
        return {
            "safe": self.safe,
            "clamped_frames": dict(self.clamped_frames),
            "peak_velocity_ratio": round(self.peak_velocity_ratio, 6),
            "peak_force_ratio": round(self.peak_force_ratio, 6),
            "self_collisions": int(self.self_collisions),
            "velocity_limited_frames": dict(self.velocity_limited_frames),
            "collision_pairs": dict(self.collision_pairs),
            "max_clamp_deg": round(self.max_clamp_deg, 4),
            "range_overshoot_deg": {j: round(v, 4) for j, v in self.range_overshoot_deg.items()},
        }


def summarize_reports(reports: list[SafetyReport]) -> dict:
    """Totals over several actions: safe fraction, actions failing each check, frames per joint, collisions."""
    if not reports:
        raise PepperSimError("summarize_reports: no reports")
    joints = list(reports[0].velocity_limited_frames)
    clamped = list(dict.fromkeys(j for r in reports for j in r.clamped_frames))  # the arms', and the hands' if driven
    return {
        "actions": len(reports),
        "safe_fraction": sum(r.safe for r in reports) / len(reports),
        "clamped_frames": {j: sum(r.clamped_frames.get(j, 0) for r in reports) for j in clamped},
        "velocity_limited_frames": {j: sum(r.velocity_limited_frames[j] for r in reports) for j in joints},
        "actions_clamped": sum(any(r.clamped_frames.values()) for r in reports),
        "actions_velocity_limited": sum(any(r.velocity_limited_frames.values()) for r in reports),
        "actions_at_effort_limit": sum(r.peak_force_ratio >= FORCE_SATURATION for r in reports),
        "actions_with_self_collision": sum(r.self_collisions > 0 for r in reports),
        "self_collision_frames": sum(r.self_collisions for r in reports),
        "peak_velocity_ratio": max(r.peak_velocity_ratio for r in reports),
        "peak_force_ratio": max(r.peak_force_ratio for r in reports),
        "range_overshoot_deg": {j: round(max(r.range_overshoot_deg.get(j, 0.0) for r in reports), 4) for j in joints},
    }
