"""Shared fixtures. Shared data is required in CI (CI=true): there a missing folder fails, never skips."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from pepper_sim.files.shared_data import icdl2022_dir, official_urdf


def _require(path: Path | None, what: str) -> Path:
    if path is None:
        if os.environ.get("CI") == "true":
            pytest.fail(f"{what} not found: set PEPPER_IMITATION_SHARED or place ../shared (required in CI)")
        pytest.skip(f"{what} not found (../shared or PEPPER_IMITATION_SHARED)")
    return path


@pytest.fixture(scope="session")
def icdl_dir() -> Path:
    """The ICDL 2022 dataset folder (traindata/, testdata/)."""
    return _require(icdl2022_dir(), "ICDL 2022 dataset")


@pytest.fixture(scope="session")
def official_urdf_path() -> Path:
    """SoftBank's full Pepper URDF (118 joints, no meshes)."""
    return _require(official_urdf(), "pepper_official.urdf")


@pytest.fixture(scope="session", autouse=True)
def demonstration_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One cache of synthetic demonstrations for the test session (never the user's); subprocesses inherit it."""
    path = tmp_path_factory.mktemp("demonstration_cache")
    before = os.environ.get("PEPPER_IMITATION_CACHE")
    os.environ["PEPPER_IMITATION_CACHE"] = str(path)
    yield path
    if before is None:
        os.environ.pop("PEPPER_IMITATION_CACHE", None)
    else:
        os.environ["PEPPER_IMITATION_CACHE"] = before
