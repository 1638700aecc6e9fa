"""Export a learned action for a real Pepper: the arguments of NAOqi's ``ALMotion.angleInterpolation``.

The action is sampled from a teaching run's final checkpoint, retargeted and executed on the
simulated Pepper; what is exported is exactly what passed the safety layer there (positions clamped
into the joint ranges, steps limited to the URDF velocities at the motion's frame rate), one key
frame per motion frame; a run that learned the hands (flag channels, `experiments.run.channels`) exports
``LHand`` and ``RHand`` too (NAOqi's open fraction, 0.02 closed .. 0.98 open). The first key frame is reached
``lead_in_s`` seconds after the call, from the home posture (arms hanging): by default the simulator's own
lead-in (a cosine ease at a quarter of each velocity limit on average, at least 0.3 s, plus 0.3 s of holding), and
never faster than the velocity limits allow.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np

from experiments.errors import ExperimentError

log = logging.getLogger(__name__)
LEAD_IN_PEAK = np.pi / 2  # peak / average speed of a cosine ease
MAX_LEAD_IN_S = 60.0  # the longest lead-in a file may ask for (key-frame times stay exact to the microsecond)
MAX_ACTIONS = 100  # actions of one file (each at most 1000 frames)
VELOCITY_TOLERANCE = 1e-3  # key-frame times are rounded to microseconds; the safety layer's steps are exact


def angle_interpolation_args(commanded_rad: np.ndarray, joints: tuple[str, ...], fps: float,
                             lead_in_s: float) -> dict[str, Any]:
    """(T, J) joint targets -> {names, angleLists (rad), timeLists (s), isAbsolute} for angleInterpolation."""
    q = np.asarray(commanded_rad, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != len(joints) or q.shape[0] == 0 or not np.isfinite(q).all():
        raise ExperimentError(f"field 'commanded_rad': need finite (T, {len(joints)}), got {q.shape}")
    if not (np.isfinite(fps) and fps > 0):
        raise ExperimentError(f"field 'fps': {fps!r} must be positive")
    check_lead_in(float(lead_in_s))
    times = [round(lead_in_s + i / fps, 6) for i in range(q.shape[0])]
    return {
        "names": list(joints),
        "angleLists": [q[:, j].tolist() for j in range(len(joints))],
        "timeLists": [list(times) for _ in joints],
        "isAbsolute": True,
    }


def check_lead_in(seconds: float | None) -> None:
    """ExperimentError unless ``seconds`` is None (the default lead-in) or a number in (0, `MAX_LEAD_IN_S`]."""
    if seconds is not None and not (np.isfinite(seconds) and 0 < seconds <= MAX_LEAD_IN_S):
        raise ExperimentError(f"field 'lead_in_s': {seconds!r} must be a number of seconds in (0, {MAX_LEAD_IN_S:g}]")


def plan_lead_in(first_rad: np.ndarray, requested_s: float | None, default_s: float) -> tuple[float, dict[str, Any]]:
    """The time to reach the first key frame from ``home``, checked against the velocity limits.

    ALMotion eases into a key frame smoothly; a cosine ease peaks at pi/2 times its average speed, so the
    shortest safe lead-in is ``pi/2 * max |first - home| / velocity limit``. None takes ``default_s`` (the
    simulator's gentler lead-in); a shorter request is stretched to the shortest safe one, with a warning.
    Returns the seconds and the file's ``safety.lead_in`` entry.
    """
    from pepper_sim.robot.joints import home_vector, limit_arrays

    # seconds at which the ease would peak exactly at the velocity limit of its busiest joint
    need = float(np.max(LEAD_IN_PEAK * np.abs(np.asarray(first_rad) - home_vector()) / limit_arrays()["velocity"]))
    shortest = float(np.ceil(need * 100.0) / 100.0)  # whole hundredths, rounded up
    check_lead_in(requested_s)
    seconds = max(default_s, shortest) if requested_s is None else float(requested_s)
    stretched = seconds < shortest
    if stretched:
        log.warning("--lead-in %.2f s would need %.1fx the velocity limit from home: stretched to %.2f s", seconds,
                    shortest / seconds, shortest)
        seconds = shortest
    return seconds, {"from": "home", "s": seconds, "requested_s": requested_s, "stretched": stretched,
                     "shortest_s": shortest, "peak_velocity_ratio": round(need / seconds, 4)}


def check_key_frames(doc: dict[str, Any]) -> dict[str, Any]:
    """Check the file as written: every time list strictly increasing from above 0 s, every step between key
    frames (and the cosine ease from ``home`` to the first) within the URDF velocity limits. Refused with an
    ExperimentError naming the field otherwise; returns the file's ``safety.key_frames`` entry."""
    from pepper_sim.robot.joints import home_vector, limit_arrays

    times = np.asarray(doc["timeLists"], dtype=np.float64)
    q = np.asarray(doc["angleLists"], dtype=np.float64)
    steps = np.diff(times, axis=1)
    if not (np.isfinite(times).all() and (times[:, 0] > 0).all() and (steps > 0).all()):
        raise ExperimentError("field 'timeLists': the key-frame times must increase strictly from above 0 s")
    velocity = limit_arrays(tuple(doc["names"]))["velocity"]
    ratio = np.abs(np.diff(q, axis=1)) / steps / velocity[:, None]
    lead = LEAD_IN_PEAK * np.abs(q[:, 0] - home_vector(tuple(doc["names"]))) / times[:, 0] / velocity
    peak = float(max(ratio.max(initial=0.0), lead.max()))
    if peak > 1.0 + VELOCITY_TOLERANCE:
        joint = doc["names"][int(np.argmax(np.maximum(ratio.max(axis=1, initial=0.0), lead)))]
        raise ExperimentError(f"field 'angleLists': {joint} would move at {peak:.4g} times its velocity limit; "
                              "the file is refused")
    return {"strictly_increasing": True, "peak_velocity_ratio": round(peak, 6)}


def run_context(run_dir: Path, method: str | None) -> tuple[Path, dict[str, np.ndarray], float, str, str]:
    """What an export needs of a run folder (teach, train or grid trial): the learner checkpoint, each class's
    arm-up flags (the judge's, `experiments.run.judge.Judge.arm_up`) and its frame rate, the retargeting (the
    run's own unless given) and the representation of its angles."""
    from experiments.run.sources import make_source
    from experiments.run.state import learner_dir, read_run_config
    from pepper_sim.retarget.frontal import arm_up_from_majority

    cfg = read_run_config(run_dir)
    train = make_source(cfg, run_dir).judge_motions().where(split="train")
    return (learner_dir(run_dir), arm_up_from_majority(train), train.fps, cfg.retarget if method is None else method,
            train.representation)


def export_action(run_dir: str | Path, label: str, n: int = 1, seed: int = 0,
                  lead_in_s: float | None = None, method: str | None = None) -> dict[str, Any]:
    """Sample ``n`` actions of ``label`` from a run's final checkpoint (teach, train or grid trial run), retarget
    them by ``method`` (None: the run's own, 3D by default), execute them back to back in the simulator through
    the safety layer, and return the angleInterpolation arguments plus provenance.

    ``lead_in_s`` None: the simulator's gentle lead-in from the home posture (see `plan_lead_in`).
    """
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_ACTIONS:  # before anything is loaded
        raise ExperimentError(f"field 'n': {n!r} must be an integer in 1..{MAX_ACTIONS}")
    check_lead_in(lead_in_s)
    from experiments.run.channels import Channels
    from pepper_sim.retarget.frontal import check_method, planar_to_joints
    from pepper_sim.robot.joints import ARM_JOINTS, HAND_JOINTS, hand_targets
    from pepper_sim.sim.simulator import PepperSimulator
    from vae.config import check_budget
    from vae.strategies import Strategy

    run_dir = Path(run_dir)
    if method is not None:
        check_method(method)
    checkpoint, arm_up, fps, method, representation = run_context(run_dir, method)
    learner = Strategy.load(checkpoint)
    check_budget(learner.model_cfg, n, "field 'n'")
    if label not in learner.classes:
        raise ExperimentError(f"{checkpoint}: field 'label': {label!r} has not been taught (classes {learner.classes})")
    x, lengths = learner.sample(label, n, seed)
    deg, flags = Channels(bool(learner.model_cfg.flag_channels), representation).decode(x, lengths)
    planar = np.concatenate([deg[i, :k] for i, k in enumerate(lengths.tolist())])
    joints = planar_to_joints(planar, arm_up.get(label), method=method, fps=fps, representation=representation)
    hands = None if flags is None else hand_targets(np.concatenate([flags[i, :k, 2:]
                                                                    for i, k in enumerate(lengths.tolist())]))
    result = PepperSimulator().replay(joints, fps=fps, hands=hands)
    lead_in_s, lead_in = plan_lead_in(result.commanded_rad[0], lead_in_s, result.lead_in_s)
    if result.hand_commanded is None:
        doc = angle_interpolation_args(result.commanded_rad, tuple(ARM_JOINTS), fps, lead_in_s)
    else:
        doc = angle_interpolation_args(np.hstack([result.commanded_rad, result.hand_commanded]),
                                       (*ARM_JOINTS, *HAND_JOINTS), fps, lead_in_s)
    doc.update(label=label, samples=n, seed=seed, fps=fps, lead_in_s=lead_in_s, retarget=method, run=str(run_dir),
               representation=representation,
               checkpoint=str(checkpoint.relative_to(run_dir)),
               safety={**result.safety.to_dict(), "lead_in": lead_in, "key_frames": check_key_frames(doc)})
    return doc
