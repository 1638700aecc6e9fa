"""The simulated world's exceptions: one base class for bad input, a subclass only where callers catch it by name.

Subclasses: ``MotionFileError`` (`pepper_sim.files.motion_file`), ``KeypointError`` (`pepper_sim.files.pose_angles`),
``PickleError`` (`pepper_sim.files.safe_pickle`) and ``SpecError`` (`pepper_sim.demonstrator.spec`).
"""

from __future__ import annotations


class PepperSimError(ValueError):
    """Bad input to the simulated world (motion files, datasets, keypoints, retargeting, safety limits, commands,
    rendering, demonstrator specs, the URDF); the message names the file or field and the value."""


class SimulationError(RuntimeError):
    """The physics went unstable (MuJoCo warning or non-finite state).

    Not a ``PepperSimError``: every command has passed the safety layer, so this is a fault of the model or the
    simulator, not bad input, and it must not pass for one (the CLI reports bad input in one line, this with its
    traceback)."""
