"""The simulated world: Pepper's arms in MuJoCo, the demonstrator, retargeting, safety and motion files."""

import os

# Headless rendering: Mesa's EGL works on CPU-only machines. Respect an explicit choice (empty = unset).
if not os.environ.get("MUJOCO_GL"):
    os.environ["MUJOCO_GL"] = "egl"
