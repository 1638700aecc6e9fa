"""Execute planar arm motions on the simulated Pepper: retarget, then replay through the safety layer."""

from __future__ import annotations

import numpy as np

from pepper_sim.motion_file import Motions
from pepper_sim.retarget import planar_to_joints
from pepper_sim.simulator import PepperSimulator, ReplayResult


def execute_planar(planar_deg: np.ndarray, arm_up: np.ndarray | None = None, fps: float = 10.0,
                   sim: PepperSimulator | None = None) -> ReplayResult:
    """Retarget (T, 4) planar degrees (arm-up flags (T, 2) or (2,); None: both arms down) and replay them.

    A new simulator is loaded when ``sim`` is None (pass one to reuse it across actions).
    """
    sim = PepperSimulator() if sim is None else sim
    return sim.replay(planar_to_joints(planar_deg, arm_up), fps=fps)


def execute_motions(motions: Motions, sim: PepperSimulator | None = None,
                    arm_up: dict[str, np.ndarray] | None = None) -> list[ReplayResult]:
    """Execute every sequence of ``motions`` at its fps; flags from the file, else ``arm_up[label]``, else down.

    All sequences run in one multi-threaded rollout (``PepperSimulator.replay_many``).
    """
    sim = PepperSimulator() if sim is None else sim
    trajectories = []
    for i in range(len(motions)):
        if motions.arm_up is not None:
            flags = motions.arm_up[i, : int(motions.lengths[i])]
        else:
            flags = None if arm_up is None else arm_up.get(str(motions.labels[i]))
        trajectories.append(planar_to_joints(motions.sequence(i), flags))
    return sim.replay_many(trajectories, fps=motions.fps)
