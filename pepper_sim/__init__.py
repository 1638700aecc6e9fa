"""The simulated world: Pepper's arms in MuJoCo, the demonstrator, retargeting, safety and motion files."""

import os

# Headless rendering: Mesa's EGL works on CPU-only machines. Respect an explicit choice.
os.environ.setdefault("MUJOCO_GL", "egl")
