"""Where a run stands, checkpointed after every step so that `--resume RUN` continues it.

A run folder holds ``run_config.json`` (its settings, written before the first step) and, under
``RUN/checkpoint/``, ``step_NNNN/learner/`` (the learner's own checkpoint), ``step_NNNN/run_state.json``
(this state) and ``latest.json`` naming the newest complete step. The pointer is written last,
atomically, so a kill at any moment leaves the previous step usable. On resume, `resume_point` validates the pointer
and the state (falling back to the newest complete step when the pointer is damaged) before `sweep_run_folder`
removes anything, and that removes only temporaries and superseded steps.
"""

from __future__ import annotations

import json
import logging
import os
import re
import shutil
import socket
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
from filelock import FileLock, Timeout

from experiments.errors import ExperimentError
from experiments.run.config import RunConfig
from pepper_sim.files.atomic_io import sweep_temporaries, write_json
from pepper_sim.files.bounded_read import MAX_TEXT_BYTES, read_bounded_text
from pepper_sim.files.labels import is_label
from pepper_sim.robot.joints import ARM_JOINTS
from validation import REQUIRED, Rule, Validated, checked, integer, parse_json, shaped

log = logging.getLogger(__name__)
CONFIG_FILE = "run_config.json"
CHECKPOINT_DIR = "checkpoint"
POINTER = "latest.json"
STATE_FILE = "run_state.json"
# The run state holds the whole curve, one row per step with figures of every learned class: about 30 kB a row at
# 12 classes, so a long curriculum outgrows the 4 MiB of other text files (this bounds 2000 such steps).
STATE_BYTES = 64 * 1024 * 1024
LEARNER_DIR = "learner"
STEP_NAME = re.compile(r"step_[0-9]{4,}", re.ASCII)
LOCK_FILE = ".lock"
OWNER_FILE = ".lock.owner"


def step_name(step: int) -> str:
    """The folder of the checkpoint after ``step`` demonstrations."""
    return f"step_{step:04d}"


def step_number(step_dir: Path) -> int:
    """The step a folder named by `step_name` stands for."""
    return int(step_dir.name.removeprefix("step_"))


@dataclass(frozen=True)
class Pointer(Validated):
    """``checkpoint/latest.json``: the newest complete step."""

    error = ExperimentError

    # Demonstrations presented when the step was written.
    step: int = checked(REQUIRED, integer(0, 10**9))
    # Its folder under checkpoint/ (`step_name` of the step).
    dir: str = checked(REQUIRED, Rule(lambda v: isinstance(v, str) and STEP_NAME.fullmatch(v) is not None,
                                      "must be a step folder name step_NNNN"))

    def check(self) -> None:
        self.require(self.dir == step_name(self.step), "dir", f"must be {step_name(self.step)!r} for step {self.step}")


def _numbers(value: Any) -> bool:
    return isinstance(value, list) and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)


@dataclass
class MotorRange(Validated):
    """Extremes of every joint command that reached the simulated motors during the run (radians)."""

    error = ExperimentError

    # Lowest command per arm joint (ARM_JOINTS order); empty until the first replay.
    low: list[float] = checked(None, Rule(_numbers, "must be a list of numbers"), factory=list)
    # Highest command per arm joint.
    high: list[float] = checked(None, Rule(_numbers, "must be a list of numbers"), factory=list)
    # Command frames seen.
    frames: int = checked(0, integer(0, 10**12))

    def check(self) -> None:
        """Both lists empty (nothing replayed yet) or one number per arm joint."""
        self.require(len(self.low) == len(self.high) and len(self.low) in (0, len(ARM_JOINTS)), "low",
                     f"must be empty or {len(ARM_JOINTS)} numbers, as high")

    def add(self, commanded_rad: np.ndarray) -> None:
        """Fold in the (T, 10) commands of one replay."""
        cmd = np.asarray(commanded_rad, dtype=np.float64)
        low, high = cmd.min(axis=0).tolist(), cmd.max(axis=0).tolist()
        self.low = low if not self.low else [min(a, b) for a, b in zip(self.low, low, strict=True)]
        self.high = high if not self.high else [max(a, b) for a, b in zip(self.high, high, strict=True)]
        self.frames += int(cmd.shape[0])


def _motors(value: Any) -> MotorRange:
    return value if isinstance(value, MotorRange) else MotorRange.from_dict(value, "RunState.motors")


_LEVELS = {"difficult": float, "medium": float, "easy": float}
_PER_CLASS_NUMBER = {str: float}
# One learning-curve row as `experiments.run.session` writes it: what the loop and the report read is typed.
CURVE_ROW = {
    "step": int, "class": str, "demos_seen": int, "presented": int, "robustness": {str: _LEVELS},
    "diversity": _PER_CLASS_NUMBER, "coverage": _PER_CLASS_NUMBER, "top_share": _PER_CLASS_NUMBER,
    "novelty": _PER_CLASS_NUMBER, "class_success": _PER_CLASS_NUMBER, "test_loss": _PER_CLASS_NUMBER,
    "failures": {str: Any}, "hint": {str: str}, "executed_robustness": {str: _LEVELS},
    "executed_reachable": {str: _LEVELS}, "safety_rate": _PER_CLASS_NUMBER, "safety": {str: Any},
    "train_rc": float, "train_kl": float, "train_total": float,
    "rehearsed": {str: {"updates": int, "medium_before": float}}, "class_done": bool, "retrained": Any,
    # teaching runs: the stop conditions still missing; frontal runs: the executed picture error and hands
    "missing?": [str], "executed_picture?": {str: {"median_pct": float, "p95_pct": float, "miss_share": float}},
    "executed_hands?": {str: float}, "heldout_balance?": {str: {"share": float, "feature": str}},
    # teaching runs: per class, the step whose model measured its executed and held-out figures (carried since)
    "measured_at?": {str: int},
}
FINISHED_ROW = {"class": str, "demos": int, "reached_target": (bool, type(None))}


@dataclass
class RunState(Validated):
    """Progress of the curriculum; every field is plain JSON so a resumed run continues bit for bit."""

    error = ExperimentError

    # Demonstrations presented so far, over all classes.
    step: int = checked(0, integer(0, 10**9))
    # Index into the curriculum of the class being taught.
    class_index: int = checked(0, integer(0, 10**6))
    # Demonstrations of that class presented so far.
    demos_seen: int = checked(0, integer(0, 10**9))
    # Consecutive demonstrations of that class whose medium robustness reached the target.
    streak: int = checked(0, integer(0, 10**9))
    # One learning-curve row per step (evaluation.forgetting's format plus extras).
    curve: list[dict[str, Any]] = checked(None, shaped([CURVE_ROW], "must be a list of curve rows"), factory=list)
    # Per finished class: {"class", "demos", "reached_target"}.
    finished: list[dict[str, Any]] = checked(None, shaped([FINISHED_ROW], "must be a list of {class, demos, "
                                                          "reached_target}"), factory=list)
    # Extremes of every command that reached the simulated motors.
    motors: MotorRange = checked(None, Rule(lambda v: isinstance(v, MotorRange | dict), "must be a motor range",
                                            _motors), factory=MotorRange)

    def check(self) -> None:
        """Rules across fields: every row judged its own class, every finished class is in the last row."""
        for row in self.curve:
            self.require(is_label(row["class"]) and row["class"] in row["robustness"], "curve",
                         "each row must judge its own class")
        last = self.curve[-1] if self.curve else None
        for done in self.finished:
            self.require(is_label(done["class"]) and last is not None and all(
                done["class"] in last[key] for key in ("robustness", "diversity", "coverage", "top_share",
                                                       "novelty")), "finished", "each class must be in the last row")
        self.require(self.class_index == len(self.finished), "class_index", "must count the finished classes")


def save_checkpoint(run_dir: Path, learner: Any, state: RunState) -> Path:
    """Write learner + state for `state.step`, point latest.json at it, drop older steps; returns the step dir."""
    root = run_dir / CHECKPOINT_DIR
    step_dir = root / step_name(state.step)
    if step_dir.exists():
        shutil.rmtree(step_dir)
    learner.save(step_dir / LEARNER_DIR)
    write_json(step_dir / STATE_FILE, state.to_dict())
    write_json(root / POINTER, {"step": state.step, "dir": step_dir.name})
    for old in root.glob("step_*"):
        if old != step_dir:
            shutil.rmtree(old, ignore_errors=True)
    log.debug("checkpoint %s written", step_dir)
    return step_dir


def read_json_file(path: Path, what: str, max_bytes: int = MAX_TEXT_BYTES) -> Any:
    """A JSON file of the run folder, bounded by ``max_bytes``, its nesting capped, finite numbers only."""
    return parse_json(read_bounded_text(path, max_bytes, what), str(path), ExperimentError)


def read_pointer(run_dir: Path) -> Pointer:
    """The run's validated ``checkpoint/latest.json``."""
    path = run_dir / CHECKPOINT_DIR / POINTER
    if not path.is_file():
        raise ExperimentError(f"{path}: no checkpoint in this run folder (was it started with `teach` or `train`?)")
    return Pointer.from_dict(read_json_file(path, "checkpoint pointer"), str(path))


def check_step(step_dir: Path, step: int | None = None) -> RunState:
    """The state of a complete step folder (its run state valid, for ``step`` if given, and its learner's manifest
    present); ExperimentError naming what is missing or damaged."""
    if step_dir.is_symlink() or not step_dir.is_dir():
        raise ExperimentError(f"{step_dir}: not a step folder of this run")
    if not (step_dir / STATE_FILE).is_file():
        raise ExperimentError(f"{step_dir}: incomplete step (no {STATE_FILE})")
    state = load_state(step_dir)
    expected = step_number(step_dir) if step is None else step
    if state.step != expected or step_dir.name != step_name(state.step):
        raise ExperimentError(f"{step_dir / STATE_FILE}: field 'step': {state.step} does not match the folder")
    if not (step_dir / LEARNER_DIR / "manifest.json").is_file():
        raise ExperimentError(f"{step_dir / LEARNER_DIR}: incomplete learner checkpoint (no manifest.json)")
    return state


def step_folders(run_dir: Path) -> list[Path]:
    """The step folders under checkpoint/, oldest first."""
    root = run_dir / CHECKPOINT_DIR
    found = [p for p in root.glob("step_*") if STEP_NAME.fullmatch(p.name)] if root.is_dir() else []
    return sorted(found, key=step_number)


def complete_steps(run_dir: Path) -> list[Path]:
    """The step folders that `check_step` accepts, oldest first."""
    complete = []
    for path in step_folders(run_dir):
        try:
            check_step(path)
        except (ValueError, OSError):  # the project's errors (all ValueErrors) and unreadable files
            continue
        complete.append(path)
    return complete


def latest_step_dir(run_dir: Path) -> Path:
    """The complete step ``latest.json`` names; ExperimentError naming the damage."""
    pointer = read_pointer(run_dir)
    step_dir = run_dir / CHECKPOINT_DIR / pointer.dir
    check_step(step_dir, pointer.step)
    return step_dir


def resume_point(run_dir: Path) -> Path | None:
    """The step a resumed run continues from: the one ``latest.json`` names when it is complete; else (a missing
    or damaged pointer) the newest complete step, with a warning; None when no step was ever complete (no
    pointer, no complete step: the run starts over). A damaged pointer without a complete step to fall back to
    is an ExperimentError that names the step folders present; nothing is deleted."""
    path = run_dir / CHECKPOINT_DIR / POINTER
    damage = None
    if path.exists() or path.is_symlink():
        try:
            return latest_step_dir(run_dir)
        except (ValueError, OSError) as exc:
            damage = " ".join(str(exc).split())
    complete = complete_steps(run_dir)
    if complete:
        if damage is not None:
            log.warning("%s; resuming from the newest complete step, %s", damage, complete[-1].name)
        return complete[-1]
    if damage is None:
        return None
    present = [p.name for p in step_folders(run_dir)]
    raise ExperimentError(f"{damage}; no complete step to resume from (step folders: {present or 'none'}); nothing "
                          f"was deleted: make {path.name} name a complete step ({{\"step\": N, \"dir\": "
                          "\"step_NNNN\"}) or start a new run")


def load_state(step_dir: Path) -> RunState:
    """Read the run state of one checkpoint folder."""
    path = step_dir / STATE_FILE
    data = read_json_file(path, "run state", STATE_BYTES)
    if not isinstance(data, dict):
        raise ExperimentError(f"{path}: the run state must be a JSON object")
    missing = sorted(set(RunState.__dataclass_fields__) - set(data))
    if missing:  # every field is written: a state without one is damaged, not old
        raise ExperimentError(f"{path}: missing field RunState.{missing[0]}")
    return RunState.from_dict(data, str(path))


def read_run_config(run_dir: Path) -> RunConfig:
    """The settings a run was started with (RUN/run_config.json)."""
    path = run_dir / CONFIG_FILE
    if not path.is_file():
        raise ExperimentError(f"{path}: not found; {run_dir} is not a run folder of `teach` or `train`")
    data = read_json_file(path, "run config")
    if not isinstance(data, dict):
        raise ExperimentError(f"{path}: the run config must be a JSON object")
    return RunConfig.from_stored(data, str(path))


def learner_dir(path: str | Path) -> Path:
    """The learner checkpoint a path stands for: a run folder's latest step, else the path itself (a learner
    checkpoint folder)."""
    path = Path(path)
    return latest_step_dir(path) / LEARNER_DIR if (path / CHECKPOINT_DIR / POINTER).is_file() else path


@contextmanager
def run_lock(run_dir: Path) -> Iterator[None]:
    """Hold ``RUN/.lock`` while writing the run; a second writer gets one error naming the holder."""
    run_dir.mkdir(parents=True, exist_ok=True)
    lock = FileLock(run_dir / LOCK_FILE, timeout=0)
    owner = run_dir / OWNER_FILE
    try:
        lock.acquire()
    except Timeout:
        try:
            info = json.loads(owner.read_text())
            holder = f"pid {info['pid']} on {info['host']} since {info['since']}"
        except (OSError, ValueError, KeyError, TypeError):
            holder = "another process"
        raise ExperimentError(f"{run_dir}: is being written by {holder}; wait for it or choose another --out") from None
    try:
        started = datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
        write_json(owner, {"pid": os.getpid(), "host": socket.gethostname(), "since": started})
        yield
    finally:
        owner.unlink(missing_ok=True)
        lock.release()


def refuse_links(run_dir: Path) -> None:
    """ExperimentError when anything inside the run folder is a symbolic link (a run writes only its own files)."""
    for folder, dirs, files in os.walk(run_dir):
        for name in (*dirs, *files):
            path = Path(folder) / name
            if path.is_symlink():
                raise ExperimentError(f"{path}: is a symbolic link; a run folder holds its own files only (replace "
                                      "it by the folder or file itself)")


def sweep_run_folder(run_dir: Path, keep: Path | None) -> list[Path]:
    """Delete what killed writers provably left: temporaries, and the step folders older than ``keep`` (the
    validated step the run resumes from: they were superseded), or every step folder when ``keep`` is None (no
    step was ever complete). Newer steps stay: the resumed run replaces them as it writes its own.

    Call only while holding `run_lock`, after `resume_point`. Returns what was removed.
    """
    removed = sweep_temporaries(run_dir)
    newest = None if keep is None else step_number(keep)
    stale = [p for p in step_folders(run_dir)
             if not p.is_symlink() and (newest is None or step_number(p) < newest)]
    for path in stale:
        shutil.rmtree(path)
    return removed + stale


def repair_pointer(run_dir: Path, step_dir: Path) -> None:
    """Point ``latest.json`` at ``step_dir`` (where `resume_point` fell back to it)."""
    pointer = Pointer(step=step_number(step_dir), dir=step_dir.name)
    write_json(run_dir / CHECKPOINT_DIR / POINTER, pointer.to_dict())
