"""Packaging: the robot files travel inside `pepper_sim`; no other installed distribution claims our top-level names.

The wheel install itself (a fresh venv, a short `teach` outside the checkout) is `.ci/wheel_check`, run by CI.
"""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import pytest

from pepper_sim.errors import PepperSimError
from pepper_sim.files.shared_data import MODELS_DIR, SHARED_ENV, shared_root
from pepper_sim.robot.joints import robot_path, scene_path, urdf_path

REPO = Path(__file__).resolve().parents[1]
TOP_LEVEL = ("validation", "pepper_sim", "vae", "evaluation", "experiments")


def test_the_robot_files_are_found_inside_the_package() -> None:
    assert Path(__import__("pepper_sim").__file__).parent / "models" == MODELS_DIR
    for path in (urdf_path(), robot_path(), scene_path()):
        assert path.is_file() and path.parent == MODELS_DIR
        # in a checkout pepper_sim/models is the top-level models/ folder itself
        assert path.read_bytes() == (REPO / "models" / path.name).read_bytes()


def test_no_other_installed_distribution_claims_our_top_level_names() -> None:
    owners = importlib.metadata.packages_distributions()
    for name in TOP_LEVEL:
        assert set(owners.get(name, [])) == {"pepper-imitation"}, (name, owners.get(name))


def test_a_shared_folder_variable_that_names_nothing_is_an_error(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv(SHARED_ENV, str(tmp_path / "missing"))
    with pytest.raises(PepperSimError, match=f"{SHARED_ENV}=.*missing: not a folder"):
        shared_root()
    monkeypatch.setenv(SHARED_ENV, str(tmp_path))
    assert shared_root() == tmp_path


def test_the_cli_names_a_shared_folder_variable_that_names_nothing(tmp_path: Path, monkeypatch, capsys) -> None:
    from experiments.cli import main

    monkeypatch.setenv(SHARED_ENV, str(tmp_path / "missing"))
    assert main(["reproduce", "--seeds", "1", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{SHARED_ENV}={tmp_path / 'missing'}: not a folder" in err[0]
    assert not (tmp_path / "out").exists()
