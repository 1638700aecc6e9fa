"""The simulated world: Pepper's arms in MuJoCo, the demonstrator, retargeting, safety and motion files."""

import os

# Headless rendering: Mesa's EGL works on CPU-only machines. Respect an explicit choice (empty = unset).
if not os.environ.get("MUJOCO_GL"):
    os.environ["MUJOCO_GL"] = "egl"
# One OpenBLAS thread unless set (read when numpy loads): the arrays here are small, and forking a video encoder
# while another thread is inside a multi-threaded OpenBLAS call can hang in OpenBLAS's fork handler.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
