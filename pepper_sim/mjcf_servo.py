"""Position-servo gains and joint dynamics of the generated MJCF, per joint size class.

Every kept joint gets one MuJoCo ``<position>`` actuator (force = kp (target - q) - kv qdot, clipped
to +-effort) and passive joint armature and damping. Joints are grouped into size classes by their
URDF effort, as in MuJoCo Menagerie; each class is a ``<default>`` carrying these numbers.

Tuning (physics at 500 Hz, implicitfast integrator; `tests/test_model.py` checks the settling):

- damping = effort / velocity limit: the torque-speed line of a DC motor (stall torque at 0 rad/s,
  none at the no-load speed). Being passive, it also brakes where the servo force is saturated.
- armature: the geared rotor's reflected inertia (about 0.01 kg m^2 for Pepper's shoulder motors);
  it also keeps the light wrist (1.5e-4 kg m^2 about its axis) stable at the 2 ms timestep.
- kp: high, so that gravity on a stretched arm (2.2 N m at the shoulder) costs under 0.4 deg and
  the servo saturates at its effort for errors above a fraction of a degree: the motors, not the
  gains, limit fast motions, as on the robot.
- kv: a damping ratio of 1 (with the passive damping) at the joint's largest inertia over the
  workspace (arm stretched: 0.07 kg m^2 with armature), so a hold at `home` does not ring; it makes
  the lag on a ramp (kv + damping) / kp = 20-25 ms, about 2.5 deg at 2 rad/s.

Measured with `PepperSimulator` (linear interpolation of the 10 fps targets, safety layer in the loop)
on the 60 training demonstrations of the ICDL 2022 data, clipped to the robot's reach and smoothed
[1, 2, 1]/4 as in tests/test_simulator.py: the worst joint's RMS error is <= 3 deg in 20/20 wave, 19/20
dance and 16/20 fly demonstrations (medians 2.4, 2.1, 1.7 deg). The misses are the shoulder rolls
saturating at 2.666 N m with the arm near horizontal, where gravity alone takes 2.2 N m: no gain
fixes that. Released 5 deg from `home`, the joints overshoot by at most 11 % of the step and hold
within 0.05 deg after 0.3 s. Trade-off: 2.5 times the kp (kv for the same damping ratio) halves the
medians (1.3, 1.1, 1.0 deg) but overshoots that release by 49 %.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields


@dataclass(frozen=True)
class ServoGains:
    """Servo and joint-dynamics parameters of one size class (revolute units; N and m for prismatic)."""

    kp: float  # position gain, N m / rad
    kv: float  # velocity gain of the actuator, N m s / rad
    armature: float  # reflected rotor inertia added to the joint, kg m^2
    damping: float  # passive joint viscous damping, N m s / rad

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ValueError(f"ServoGains: field '{f.name}' must be a finite number >= 0, got {value!r}")
        if self.kp <= 0:
            raise ValueError(f"ServoGains: field 'kp' must be > 0, got {self.kp!r}")


@dataclass(frozen=True)
class ServoTuning:
    """Gains of the three size classes and the effort thresholds that assign a joint to a class."""

    # ShoulderPitch, ElbowYaw, HeadYaw (5.428 N m, 7.34 rad/s): they carry the whole arm or head.
    large: ServoGains = field(default_factory=lambda: ServoGains(kp=600.0, kv=12.0, armature=0.01, damping=0.74))
    # ShoulderRoll, ElbowRoll, HeadPitch (2.666 N m, 9.23 rad/s).
    medium: ServoGains = field(default_factory=lambda: ServoGains(kp=400.0, kv=10.0, armature=0.005, damping=0.29))
    # WristYaw (0.2014 N m, 17.4 rad/s): only the hand's small inertia about the forearm axis.
    small: ServoGains = field(default_factory=lambda: ServoGains(kp=30.0, kv=0.36, armature=0.001, damping=0.0116))
    large_min_effort: float = 4.0  # joints with effort >= this (N m) are "large"
    medium_min_effort: float = 1.0  # joints with effort >= this (N m) and below large are "medium"

    def __post_init__(self) -> None:
        for name in ("large", "medium", "small"):
            if not isinstance(getattr(self, name), ServoGains):
                raise ValueError(f"ServoTuning: field '{name}' must be a ServoGains, got {getattr(self, name)!r}")
        if not (0 < self.medium_min_effort < self.large_min_effort < math.inf):
            raise ValueError(
                f"ServoTuning: fields 'medium_min_effort' < 'large_min_effort' must be positive and finite, got "
                f"{self.medium_min_effort!r}, {self.large_min_effort!r}"
            )

    def size_class(self, effort: float) -> str:
        """The class name ("large", "medium" or "small") of a joint with this URDF effort."""
        if effort >= self.large_min_effort:
            return "large"
        return "medium" if effort >= self.medium_min_effort else "small"

    def gains(self, size_class: str) -> ServoGains:
        """The gains of a class name returned by `size_class`."""
        return getattr(self, size_class)
