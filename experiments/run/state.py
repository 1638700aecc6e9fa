"""Where a run stands, checkpointed after every step so that `--resume RUN` continues it.

A run folder holds ``run_config.json`` (its settings, written before the first step) and, under
``RUN/checkpoint/``, ``step_NNNN/learner/`` (the learner's own checkpoint), ``step_NNNN/run_state.json``
(this state) and ``latest.json`` naming the newest complete step. The pointer is written last,
atomically, so a kill at any moment leaves the previous step usable.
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
from pepper_sim.files.bounded_read import read_bounded_text
from validation import Rule, Validated, checked, integer

log = logging.getLogger(__name__)
CONFIG_FILE = "run_config.json"
CHECKPOINT_DIR = "checkpoint"
POINTER = "latest.json"
STATE_FILE = "run_state.json"
LEARNER_DIR = "learner"
STEP_NAME = re.compile(r"step_[0-9]{4,}", re.ASCII)
LOCK_FILE = ".lock"
OWNER_FILE = ".lock.owner"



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

    def add(self, commanded_rad: np.ndarray) -> None:
        """Fold in the (T, 10) commands of one replay."""
        cmd = np.asarray(commanded_rad, dtype=np.float64)
        low, high = cmd.min(axis=0).tolist(), cmd.max(axis=0).tolist()
        self.low = low if not self.low else [min(a, b) for a, b in zip(self.low, low, strict=True)]
        self.high = high if not self.high else [max(a, b) for a, b in zip(self.high, high, strict=True)]
        self.frames += int(cmd.shape[0])


def _motors(value: Any) -> MotorRange:
    return value if isinstance(value, MotorRange) else MotorRange.from_dict(value, "RunState.motors")


def _rows(value: Any) -> bool:
    return isinstance(value, list) and all(isinstance(row, dict) for row in value)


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
    curve: list[dict[str, Any]] = checked(None, Rule(_rows, "must be a list of objects"), factory=list)
    # Per finished class: {"class", "demos", "reached_target"}.
    finished: list[dict[str, Any]] = checked(None, Rule(_rows, "must be a list of objects"), factory=list)
    # Extremes of every command that reached the simulated motors.
    motors: MotorRange = checked(None, Rule(lambda v: isinstance(v, MotorRange | dict), "must be a motor range",
                                            _motors), factory=MotorRange)


def save_checkpoint(run_dir: Path, learner: Any, state: RunState) -> Path:
    """Write learner + state for `state.step`, point latest.json at it, drop older steps; returns the step dir."""
    root = run_dir / CHECKPOINT_DIR
    step_dir = root / f"step_{state.step:04d}"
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


def _read_json_file(path: Path, what: str) -> Any:
    try:
        return json.loads(read_bounded_text(path, what=what))
    except json.JSONDecodeError as exc:
        raise ExperimentError(f"{path}: not valid JSON ({exc})") from None


def latest_step_dir(run_dir: Path) -> Path:
    """The newest complete checkpoint folder of a run; ExperimentError when there is none."""
    pointer = run_dir / CHECKPOINT_DIR / POINTER
    if not pointer.is_file():
        raise ExperimentError(f"{pointer}: no checkpoint in this run folder (was it started with `teach` or `train`?)")
    data = _read_json_file(pointer, "checkpoint pointer")
    name = data.get("dir") if isinstance(data, dict) else None
    if not isinstance(name, str) or not STEP_NAME.fullmatch(name):
        raise ExperimentError(f"{pointer}: field 'dir': unreadable checkpoint pointer ({name!r})")
    step_dir = pointer.parent / name
    if not (step_dir / STATE_FILE).is_file():
        raise ExperimentError(f"{pointer}: field 'dir': {step_dir.name!r} has no {STATE_FILE}")
    return step_dir


def load_state(step_dir: Path) -> RunState:
    """Read the run state of one checkpoint folder."""
    path = step_dir / STATE_FILE
    data = _read_json_file(path, "run state")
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
    data = _read_json_file(path, "run config")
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


def sweep_run_folder(run_dir: Path) -> list[Path]:
    """Delete what killed writers left: temporaries, and step folders that latest.json does not name.

    Call only while holding `run_lock`. Returns what was removed.
    """
    removed = sweep_temporaries(run_dir)
    root = run_dir / CHECKPOINT_DIR
    pointer = root / POINTER
    try:
        keep = json.loads(pointer.read_text()).get("dir") if pointer.is_file() else None
    except (json.JSONDecodeError, AttributeError, OSError):
        keep = None
    stale = [p for p in root.glob("step_*") if p.name != keep]
    for path in stale:
        shutil.rmtree(path, ignore_errors=True)
    return removed + stale


def has_checkpoint(run_dir: Path) -> bool:
    """Whether the run has a complete checkpoint (its pointer exists)."""
    return (run_dir / CHECKPOINT_DIR / POINTER).is_file()
