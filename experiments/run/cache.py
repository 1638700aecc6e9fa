"""A cache of synthetic demonstrations: what the demonstrator rendered and read, stored by everything it depends on.

The synthetic demonstrator renders a person and reads the angles back from the pixels; the judge's
90 demonstrations cost most of a default run. Their result is a function of the demonstrator's code,
its class specs (the keys carry their digests), the library versions and the seeds, so a motion file
stored under a digest of all of them is the same result, read back in milliseconds.
``PEPPER_IMITATION_CACHE`` names the folder (``off`` disables the cache); the default is
``$XDG_CACHE_HOME/pepper-imitation`` or ``~/.cache/pepper-imitation``. A damaged entry is recomputed, never trusted.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any

from pepper_sim.files.motion_file import Motions, read_motions, write_motions

ENV = "PEPPER_IMITATION_CACHE"
log = logging.getLogger(__name__)


def cache_dir() -> Path | None:
    """The cache folder, or None when ``PEPPER_IMITATION_CACHE=off``."""
    value = os.environ.get(ENV)
    if value is not None:
        return None if value.strip().lower() == "off" else Path(value)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "pepper-imitation"


@cache
def demonstrator_version() -> str:
    """A digest of what the demonstrator's output depends on besides its seeds and class specs (the callers' keys
    carry those): its source and the versions of the renderer, the image library and numpy."""
    import cv2
    import mujoco
    import numpy as np

    import pepper_sim

    root = Path(pepper_sim.__file__).parent
    files = sorted([*(root / "demonstrator").glob("*.py"), root / "files" / "pose_angles.py",
                    root / "files" / "motion_file.py"])
    h = hashlib.sha256()
    for path in files:
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    h.update(f"{mujoco.__version__} {cv2.__version__} {np.__version__} {os.environ.get('MUJOCO_GL')}".encode())
    return h.hexdigest()


def cached_motions(kind: str, key: dict[str, Any], compute: Callable[[], Motions]) -> Motions:
    """``compute()``'s motions, stored under a digest of ``key`` and the demonstrator's version; read back next
    time."""
    root = cache_dir()
    if root is None:
        return compute()
    digest = hashlib.sha256(json.dumps({"version": demonstrator_version(), **key}, sort_keys=True).encode())
    path = root / kind / f"{digest.hexdigest()[:32]}.npz"
    if path.is_file():
        try:
            return read_motions(path)
        except (ValueError, OSError) as exc:
            log.warning("%s: unreadable cache entry, recomputed (%s)", path, exc)
    motions = compute()
    try:
        write_motions(path, motions)
    except OSError as exc:  # a read-only or full cache only costs the time
        log.warning("%s: cache entry not written (%s)", path, exc)
    return motions
