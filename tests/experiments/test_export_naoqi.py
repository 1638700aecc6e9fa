"""The NAOqi export format: ALMotion.angleInterpolation(names, angleLists, timeLists, isAbsolute)."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.cli import main
from experiments.errors import ExperimentError
from experiments.export_naoqi import angle_interpolation_args
from pepper_sim.robot.joints import ARM_JOINTS


def test_args_are_per_joint_lists_with_increasing_times() -> None:
    q = np.linspace(-1.0, 1.0, 30)[:, None] * np.arange(1, 11)[None, :] / 10
    doc = angle_interpolation_args(q, ARM_JOINTS, fps=10.0, lead_in_s=1.5)
    assert doc["names"] == list(ARM_JOINTS)
    assert doc["isAbsolute"] is True
    assert len(doc["angleLists"]) == len(doc["timeLists"]) == 10
    for j in range(10):
        assert doc["angleLists"][j] == pytest.approx(q[:, j].tolist())
        times = doc["timeLists"][j]
        assert len(times) == 30
        assert times[0] == pytest.approx(1.5)
        assert np.diff(times) == pytest.approx(np.full(29, 0.1))


@pytest.mark.parametrize(("kwargs", "needle"), [
    ({"commanded_rad": np.zeros((5, 9))}, "commanded_rad"),
    ({"commanded_rad": np.full((5, 10), np.nan)}, "commanded_rad"),
    ({"fps": 0.0}, "fps"),
    ({"lead_in_s": -1.0}, "lead_in_s"),
])
def test_bad_arguments_name_the_field(kwargs: dict, needle: str) -> None:
    args = {"commanded_rad": np.zeros((5, 10)), "joints": ARM_JOINTS, "fps": 10.0, "lead_in_s": 1.0} | kwargs
    with pytest.raises(ExperimentError, match=needle):
        angle_interpolation_args(**args)


def test_export_of_a_folder_that_is_no_run_exits_2(tmp_path, capsys) -> None:
    out = tmp_path / "wave.json"
    assert main(["export", str(tmp_path), "--label", "wave", "--out", str(out)]) == 2
    assert "run_config.json" in capsys.readouterr().err
    assert not out.exists()
