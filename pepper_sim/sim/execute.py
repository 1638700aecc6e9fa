"""Execute planar arm motions on the simulated Pepper: retarget, then replay through the safety layer."""

from __future__ import annotations

import numpy as np

from pepper_sim.files.motion_file import Motions
from pepper_sim.retarget.frontal import planar_to_joints
from pepper_sim.sim.simulator import PepperSimulator, ReplayResult


def execute_planar(planar_deg: np.ndarray, arm_up: np.ndarray | None = None, fps: float = 10.0,
                   sim: PepperSimulator | None = None, method: str = "3d",
                   representation: str = "dataset") -> ReplayResult:
    """Retarget (T, 4) planar degrees (arm-up flags (T, 2) or (2,)) by ``method`` and replay them.

    Flags None: the 3D method leaves each arm free, the planar one puts both down. A new simulator is
    loaded when ``sim`` is None (pass one to reuse it across actions).
    """
    joints = planar_to_joints(planar_deg, arm_up, method=method, fps=fps,  # raises before anything is sent
                              representation=representation)
    sim = PepperSimulator() if sim is None else sim
    return sim.replay(joints, fps=fps)


def motion_flags(motions: Motions, i: int, arm_up: dict[str, np.ndarray] | None = None) -> np.ndarray | None:
    """Sequence ``i``'s arm-up flags: from the file, else ``arm_up[label]``, else None."""
    if motions.arm_up is not None:
        return motions.arm_up[i, : int(motions.lengths[i])]
    return None if arm_up is None else arm_up.get(str(motions.labels[i]))


def retarget_motions(motions: Motions, arm_up: dict[str, np.ndarray] | None = None,
                     method: str = "3d") -> list[np.ndarray]:
    """(T_i, 10) joint targets of every sequence of ``motions`` (flags as in ``motion_flags``; frontal motions
    name their pictures without them)."""
    return [planar_to_joints(motions.sequence(i), motion_flags(motions, i, arm_up), method=method, fps=motions.fps,
                             representation=motions.representation) for i in range(len(motions))]


def execute_motions(motions: Motions, sim: PepperSimulator | None = None,
                    arm_up: dict[str, np.ndarray] | None = None, method: str = "3d") -> list[ReplayResult]:
    """Execute every sequence of ``motions`` at its fps; flags from the file, else ``arm_up[label]``, else None.

    All sequences are retargeted first (a bad one raises before any is sent), then run in one
    multi-threaded rollout (``PepperSimulator.replay_many``).
    """
    trajectories = retarget_motions(motions, arm_up, method)
    sim = PepperSimulator() if sim is None else sim
    return sim.replay_many(trajectories, fps=motions.fps)


def measured_motions(motions: Motions, results: list[ReplayResult], source: str) -> Motions:
    """What the robot showed: the measured planar angles (in ``motions``' representation) and arm-up flags of each
    replayed sequence, with the same labels, lengths, fps and split as ``motions``."""
    lengths = motions.lengths.tolist()
    frontal = motions.representation == "frontal"
    return Motions.from_sequences([(r.frontal_deg if frontal else r.planar_deg)[:n]
                                   for r, n in zip(results, lengths, strict=True)],
                                  motions.labels.tolist(), fps=motions.fps,
                                  arm_up=[r.arm_up[:n] for r, n in zip(results, lengths, strict=True)],
                                  split=None if motions.split is None else motions.split.tolist(), source=source,
                                  representation=motions.representation)
