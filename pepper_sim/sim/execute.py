"""Execute planar arm motions on the simulated Pepper: retarget, then replay through the safety layer."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pepper_sim.files.motion_file import FPS, Motions
from pepper_sim.files.pose_angles import DEFAULT_REPRESENTATION
from pepper_sim.retarget.frontal import planar_to_joints
from pepper_sim.retarget.methods import DEFAULT_METHOD
from pepper_sim.sim.simulator import PepperSimulator, ReplayResult


def execute_planar(planar_deg: np.ndarray, arm_up: np.ndarray | None = None, fps: float = FPS,
                   sim: PepperSimulator | None = None, method: str = DEFAULT_METHOD,
                   representation: str = DEFAULT_REPRESENTATION) -> ReplayResult:
    """Retarget (T, 4) planar degrees (arm-up flags (T, 2) or (2,)) by ``method`` and replay them.

    Flags None: the 3D method leaves each arm free, the planar one puts both down. A new simulator is
    loaded when ``sim`` is None (pass one to reuse it across actions).
    """
    joints = planar_to_joints(planar_deg, arm_up, method=method, fps=fps,  # raises before anything is sent
                              representation=representation)
    sim = PepperSimulator() if sim is None else sim
    return sim.replay(joints, fps=fps)


def retarget_all(planar_deg: Sequence[np.ndarray], arm_up: Sequence[np.ndarray | None], fps: float = FPS,
                 method: str = DEFAULT_METHOD, representation: str = DEFAULT_REPRESENTATION) -> list[np.ndarray]:
    """(T_i, 10) joint targets of every (T_i, 4) planar sequence with its arm-up flags (or None)."""
    return [planar_to_joints(planar, flags, method=method, fps=fps, representation=representation)
            for planar, flags in zip(planar_deg, arm_up, strict=True)]


def execute_all(planar_deg: Sequence[np.ndarray], arm_up: Sequence[np.ndarray | None], fps: float = FPS,
                sim: PepperSimulator | None = None, method: str = DEFAULT_METHOD,
                representation: str = DEFAULT_REPRESENTATION) -> list[ReplayResult]:
    """Retarget every sequence first (a bad one raises before any is sent), then replay them all in one
    multi-threaded rollout (``PepperSimulator.replay_many``; a new simulator when ``sim`` is None)."""
    trajectories = retarget_all(planar_deg, arm_up, fps, method, representation)
    sim = PepperSimulator() if sim is None else sim
    return sim.replay_many(trajectories, fps=fps)


def motion_flags(motions: Motions, i: int, arm_up: dict[str, np.ndarray] | None = None) -> np.ndarray | None:
    """Sequence ``i``'s arm-up flags: from the file, else ``arm_up[label]``, else None."""
    if motions.arm_up is not None:
        return motions.arm_up[i, : int(motions.lengths[i])]
    return None if arm_up is None else arm_up.get(str(motions.labels[i]))


def _sequences_and_flags(motions: Motions, arm_up: dict[str, np.ndarray] | None) -> tuple[list, list]:
    n = len(motions)
    return [motions.sequence(i) for i in range(n)], [motion_flags(motions, i, arm_up) for i in range(n)]


def retarget_motions(motions: Motions, arm_up: dict[str, np.ndarray] | None = None,
                     method: str = DEFAULT_METHOD) -> list[np.ndarray]:
    """(T_i, 10) joint targets of every sequence of ``motions`` (flags as in ``motion_flags``; frontal motions
    name their pictures without them)."""
    return retarget_all(*_sequences_and_flags(motions, arm_up), motions.fps, method, motions.representation)


def execute_motions(motions: Motions, sim: PepperSimulator | None = None,
                    arm_up: dict[str, np.ndarray] | None = None, method: str = DEFAULT_METHOD) -> list[ReplayResult]:
    """Execute every sequence of ``motions`` at its fps (flags as in ``motion_flags``) by `execute_all`."""
    return execute_all(*_sequences_and_flags(motions, arm_up), motions.fps, sim, method, motions.representation)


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
