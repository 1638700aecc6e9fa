"""Position-servo gains and joint dynamics of the generated MJCF, per joint size class.

Every kept joint gets one MuJoCo ``<position>`` actuator (force = kp (ctrl - q) - kv qdot, clipped to
+-effort), passive joint armature and damping, and gravity compensation paid by the motor: bodies carry
``gravcomp="1"`` and joints ``actuatorgravcomp``, so the weight of the links is added to the actuator
force and the joint's ``actuatorfrcrange`` (+-effort) clips the sum, as a real motor holding an arm.
Joints are grouped into size classes by their URDF effort, as in MuJoCo Menagerie; each class is a
``<default>`` carrying these numbers.

The servo law (`pepper_sim.sim.simulator` builds the controls): a reference r(t), linear between the 10 fps
frames, is sent with velocity feed-forward, ctrl = r + (kv / kp) dr/dt, so that
force = kp (r - q) + kv (dr/dt - qdot) + gravity: the servo damps the velocity error, not the velocity,
and a ramp is followed without lag.

Tuning (physics at 100 Hz, the cycle of NAOqi's DCM motor loop; implicitfast integrator;
`tests/pepper_sim/test_mjcf_model.py` checks the settling):

- damping = effort / velocity limit: the torque-speed line of a DC motor (stall torque at 0 rad/s,
  none at the no-load speed). Being passive, it also brakes where the servo force is saturated.
- armature: the geared rotor's reflected inertia (about 0.01-0.02 kg m^2 for Pepper's shoulder
  motors); it keeps the smallest joint inertias (the elbow yaw of a straight arm, the wrist) stable
  at the 10 ms step: the explicit position term needs sqrt(kp / (inertia + armature)) * 10 ms < 2,
  and it stays below 0.6 for every posture.
- kv: capped by the step. Where a servo saturates, MuJoCo drops its force derivative, so its
  damping acts explicitly; with 10 ms * (kv + damping) / inertia above 2 the joint then locks into a
  limit cycle, flipping between +-effort at every step. It is 1.5 at the smallest inertia here (the
  elbow yaw of a straight arm, with armature), 1.2 (elbow roll) and 1.1 (wrist).
- kp: a damping ratio of 0.8-0.9 at the stretched arm's inertia (1.0-1.6 at the smallest), so a
  release from a few degrees does not ring. With the feed-forward and gravity compensation the gains
  only have to reject the corners of the 10 fps reference and the unmodelled inertia: a stiffer,
  faster servo (kp 250, kv 8) tracked the real demonstrations no better and locked into the limit
  cycle at 10 ms.

Measured with `PepperSimulator` (safety layer in the loop) on the 60 training demonstrations of the
ICDL 2022 data, clipped to the robot's reach and smoothed [1, 2, 1]/4 as in tests/pepper_sim/test_simulator.py:
see the README's servo table for the figures. The misses are the shoulder rolls saturating at
2.666 N m with the arm near horizontal, where gravity alone takes 2.2 N m: no gain fixes that.
"""

from __future__ import annotations

from dataclasses import dataclass

from pepper_sim.errors import PepperSimError
from validation import NON_NEGATIVE, POSITIVE, REQUIRED, Rule, Validated, boolean, checked


@dataclass(frozen=True)
class ServoGains(Validated):
    """Servo and joint-dynamics parameters of one size class (revolute units; N and m for prismatic)."""

    error = PepperSimError

    kp: float = checked(REQUIRED, POSITIVE)  # position gain, N m / rad
    kv: float = checked(REQUIRED, NON_NEGATIVE)  # velocity gain of the actuator, N m s / rad
    armature: float = checked(REQUIRED, NON_NEGATIVE)  # reflected rotor inertia added to the joint, kg m^2
    damping: float = checked(REQUIRED, NON_NEGATIVE)  # passive joint viscous damping, N m s / rad


_GAINS = Rule(lambda v: isinstance(v, ServoGains), "must be a ServoGains")


@dataclass(frozen=True)
class ServoTuning(Validated):
    """Gains of the three size classes and the effort thresholds that assign a joint to a class."""

    error = PepperSimError

    # ShoulderPitch, ElbowYaw, HeadYaw (5.428 N m, 7.34 rad/s): they carry the whole arm or head.
    large: ServoGains = checked(None, _GAINS, factory=lambda: ServoGains(kp=60.0, kv=3.3, armature=0.025, damping=0.74))
    # ShoulderRoll, ElbowRoll, HeadPitch (2.666 N m, 9.23 rad/s).
    medium: ServoGains = checked(None, _GAINS, factory=lambda: ServoGains(kp=80.0, kv=4.0, armature=0.025,
                                                                           damping=0.29))
    # WristYaw (0.2014 N m, 17.4 rad/s): only the hand's small inertia about the forearm axis.
    small: ServoGains = checked(None, _GAINS, factory=lambda: ServoGains(kp=10.0, kv=0.35, armature=0.003,
                                                                          damping=0.0116))
    large_min_effort: float = checked(4.0, POSITIVE)  # joints with effort >= this (N m) are "large"
    medium_min_effort: float = checked(1.0, POSITIVE)  # joints with effort >= this (N m) and below large are "medium"
    # Motors also carry the links' weight, within their effort (a simulator choice).
    gravity_compensation: bool = checked(True, boolean())

    def check(self) -> None:
        self.require(self.medium_min_effort < self.large_min_effort, "medium_min_effort",
                     f"must be below large_min_effort={self.large_min_effort!r}")

    def size_class(self, effort: float) -> str:
        """The class name ("large", "medium" or "small") of a joint with this URDF effort."""
        if effort >= self.large_min_effort:
            return "large"
        return "medium" if effort >= self.medium_min_effort else "small"

    def gains(self, size_class: str) -> ServoGains:
        """The gains of a class name returned by `size_class`."""
        return getattr(self, size_class)
