"""Atomic file writes: a reader never sees a half-written report, motion file or video."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from pepper_sim.errors import PepperSimError


def atomic_write(path: str | os.PathLike[str], write: Callable[[IO[bytes]], Any]) -> Path:
    """Call ``write(fileobj)`` on a temporary file beside ``path``, fsync, then rename over ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, 0o644)  # mkstemp creates 0600; outputs are ordinary readable files
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def path_inside(root: str | os.PathLike[str], relative: str) -> Path:
    """``root / relative``, refused (ValueError naming both) unless it resolves to a place inside ``root``."""
    base = Path(root).resolve()
    path = (base / relative).resolve()
    if not path.is_relative_to(base) or path == base:
        raise PepperSimError(f"{root}: refused path {relative!r}: it leaves the folder")
    return path


TEMP_SUFFIXES = (".tmp", ".old")  # `atomic_write` and the learner's checkpoint folders name their temporaries so


def sweep_temporaries(folder: str | os.PathLike[str]) -> list[Path]:
    """Delete the ``.*.tmp`` / ``.*.old`` files and folders that killed writers left under ``folder``."""
    found = [p for p in Path(folder).rglob(".*") if p.name.endswith(TEMP_SUFFIXES)]
    for path in sorted(found, key=lambda p: len(p.parts), reverse=True):
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
    return found


def write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented JSON, atomically."""
    text = json.dumps(obj, indent=2, sort_keys=False, allow_nan=False) + "\n"
    return atomic_write(path, lambda f: f.write(text.encode()))


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write UTF-8 text atomically."""
    return atomic_write(path, lambda f: f.write(text.encode()))
