"""Locate the read-only shared data (the ICDL 2022 dataset, SoftBank's URDF) beside a checkout."""

from __future__ import annotations

import os
from pathlib import Path

from pepper_sim.errors import PepperSimError

REPO_ROOT = Path(__file__).resolve().parents[2]
# The robot files: the top-level models/ of a checkout (pepper_sim/models links to it), copied into the wheel.
MODELS_DIR = Path(__file__).resolve().parents[1] / "models"
SHARED_ENV = "PEPPER_IMITATION_SHARED"


def shared_root() -> Path | None:
    """Return `$PEPPER_IMITATION_SHARED` (an error when it names no folder), else `../shared` beside the checkout."""
    env = os.environ.get(SHARED_ENV)
    if env:
        if not Path(env).is_dir():
            raise PepperSimError(f"{SHARED_ENV}={env}: not a folder (unset it to use ../shared)")
        return Path(env)
    beside = REPO_ROOT.parent / "shared"
    return beside if beside.is_dir() else None


def icdl2022_dir() -> Path | None:
    """Return the ICDL 2022 dataset folder if the shared data is present."""
    root = shared_root()
    path = root / "datasets" / "icdl2022" if root else None
    return path if path is not None and path.is_dir() else None


def official_urdf() -> Path | None:
    """Return SoftBank's full Pepper URDF if the shared data is present."""
    root = shared_root()
    path = root / "models" / "pepper_official.urdf" if root else None
    return path if path is not None and path.is_file() else None
