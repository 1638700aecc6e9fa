"""Locate the read-only shared data (the ICDL 2022 dataset, SoftBank's URDF) beside a checkout."""

from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
MODELS_DIR = REPO_ROOT / "models"


def shared_root() -> Path | None:
    """Return `$PEPPER_IMITATION_SHARED`, else `../shared` next to the repository, else None."""
    env = os.environ.get("PEPPER_IMITATION_SHARED")
    candidates = [Path(env)] if env else []
    candidates.append(REPO_ROOT.parent / "shared")
    for path in candidates:
        if path.is_dir():
            return path
    return None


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
