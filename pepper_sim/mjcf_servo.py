"""Position-servo gains and joint dynamics of the generated MJCF, per joint size class.

Every kept joint gets one MuJoCo ``<position>`` actuator (force = kp (target - q) - kv qdot, clipped
to +-effort) and passive joint armature and damping. Joints are grouped into size classes by their
URDF effort, as in MuJoCo Menagerie; each class is a ``<default>`` carrying these numbers.

Tuning (physics at 500 Hz, implicitfast integrator; measured with a linear-interpolation replay of
10 fps targets, `tests/test_model.py` checks the settling):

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

Measured (20 training demonstrations per class of the ICDL 2022 data, clipped to the robot's reach
and velocity limits, the arm-up flag per sequence): median per-sequence RMS error of the worst joint
3.1 deg (wave), 2.7 (dance), 4.2 (fly); the errors come from the shoulder rolls, saturated at 2.666
N m while holding a near-horizontal arm (gravity alone takes 2.2 N m there). After a 10 deg ramp at
the velocity limit the joints overshoot home by at most 2.4 deg, then hold within 0.05 deg.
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
