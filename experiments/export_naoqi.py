"""Export a learned action for a real Pepper: the arguments of NAOqi's ``ALMotion.angleInterpolation``.

The action is sampled from a teaching run's final checkpoint, retargeted and executed on the
simulated Pepper; what is exported is exactly what passed the safety layer there (positions clamped
into the joint ranges, steps limited to the URDF velocities at the motion's frame rate), one key
frame per motion frame. The first key frame is reached ``lead_in_s`` seconds after the call (by default the simulator's
own lead-in from the home posture), so the arms travel gently to the action's start.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


class ExportError(ValueError):
    """An export request names an unknown class or a bad value; the message names the field."""


def angle_interpolation_args(commanded_rad: np.ndarray, joints: tuple[str, ...], fps: float,
                             lead_in_s: float) -> dict[str, Any]:
    """(T, J) joint targets -> {names, angleLists (rad), timeLists (s), isAbsolute} for angleInterpolation."""
    q = np.asarray(commanded_rad, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != len(joints) or q.shape[0] == 0 or not np.isfinite(q).all():
        raise ExportError(f"field 'commanded_rad': need finite (T, {len(joints)}), got {q.shape}")
    if not (np.isfinite(fps) and fps > 0):
        raise ExportError(f"field 'fps': {fps!r} must be positive")
    if not (np.isfinite(lead_in_s) and lead_in_s > 0):
        raise ExportError(f"field 'lead_in_s': {lead_in_s!r} must be positive")
    times = [round(lead_in_s + i / fps, 6) for i in range(q.shape[0])]
    return {
        "names": list(joints),
        "angleLists": [q[:, j].tolist() for j in range(len(joints))],
        "timeLists": [list(times) for _ in joints],
        "isAbsolute": True,
    }


def export_action(run_dir: str | Path, label: str, n: int = 1, seed: int = 0,
                  lead_in_s: float | None = None) -> dict[str, Any]:
    """Sample ``n`` actions of ``label`` from the run's final checkpoint, execute them back to back in the
    simulator through the safety layer, and return the angleInterpolation arguments plus provenance.

    ``lead_in_s`` None: the first key frame comes when it came in the simulator, after its gentle lead-in
    move from the home posture (arms hanging) to the action's first pose.
    """
    from experiments.teach import read_run_config
    from experiments.teach_eval import Judge
    from experiments.teach_sources import make_source
    from experiments.teach_state import LEARNER_DIR, latest_step_dir
    from pepper_sim.execute import execute_planar
    from pepper_sim.joints import ARM_JOINTS
    from vae.data import denormalize
    from vae.strategies import Strategy

    run_dir = Path(run_dir)
    cfg = read_run_config(run_dir)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ExportError(f"field 'n': {n!r} must be an integer >= 1")
    step_dir = latest_step_dir(run_dir)
    learner = Strategy.load(step_dir / LEARNER_DIR)
    if label not in learner.classes:
        raise ExportError(f"{step_dir}: field 'label': {label!r} has not been taught (classes {learner.classes})")
    source = make_source(cfg.data, cfg.seed, cfg.classes, cfg.reference_demos, cfg.heldout_demos, run_dir)
    judge = Judge.from_motions(source.judge_motions(), source.describe())
    x, lengths = learner.sample(label, n, seed)
    deg = denormalize(x)
    planar = np.concatenate([deg[i, :k] for i, k in enumerate(lengths.tolist())])
    result = execute_planar(planar, judge.arm_up[label], fps=judge.fps)
    lead_in_s = result.lead_in_s if lead_in_s is None else lead_in_s
    doc = angle_interpolation_args(result.commanded_rad, tuple(ARM_JOINTS), judge.fps, lead_in_s)
    doc.update(label=label, samples=n, seed=seed, fps=judge.fps, lead_in_s=lead_in_s, run=str(run_dir),
               checkpoint=step_dir.name, safety=result.safety.to_dict())
    return doc

