"""`pepper-imitate demo`: motion file (with split) and video from the synthetic demonstrator."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest

from experiments.cli import main
from experiments.commands.demo import parse_split, select_labels
from experiments.errors import ExperimentError
from pepper_sim.files.motion_file import read_motions


def test_demo_writes_a_split_motion_file_and_a_video(tmp_path, capsys):
    out, video = tmp_path / "demos.npz", tmp_path / "demo.mp4"
    assert main(["demo", "--label", "wave,fly", "--split", "2,1", "--seed", "3", "--video", str(video),
                 "--out", str(out)]) == 0
    m = read_motions(out)
    assert m.labels.tolist() == ["wave"] * 3 + ["fly"] * 3
    assert m.split.tolist() == ["train", "train", "test"] * 2
    assert m.arm_up is not None and m.hand_open is not None
    assert np.all((m.lengths >= 27) & (m.lengths <= 33))
    frames = iio.imread(video)
    assert frames.shape[0] == int(m.lengths.sum()) and frames.shape[1:3] == (240, 320)
    printed = capsys.readouterr().out
    assert "extraction error" in printed and "median" in printed
    again = tmp_path / "again.npz"
    assert main(["demo", "--label", "wave,fly", "--split", "2,1", "--seed", "3", "--out", str(again)]) == 0
    np.testing.assert_array_equal(read_motions(again).angles_deg, m.angles_deg)


@pytest.mark.parametrize(("argv", "message"), [
    (["--label", "juggle"], "--label"),
    (["--label", "wave", "-n", "0"], "'-n'"),
    (["--label", "wave", "--split", "2"], "--split"),
    (["--label", "wave", "--split", "2,1", "-n", "5"], "'-n'"),
    (["--label", "wave", "--video", "x.avi"], "--video"),
])
def test_bad_arguments_exit_2_and_write_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / "demos.npz"
    assert main(["demo", *argv, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_out_must_be_npz(tmp_path, capsys):
    assert main(["demo", "--label", "wave", "--out", str(tmp_path / "demos.txt")]) == 2
    assert "'.npz'" in capsys.readouterr().err


def test_parse_split():
    assert parse_split(None, None) == (20, None)
    assert parse_split("20,10", None) == (30, ["train"] * 20 + ["test"] * 10)
    assert parse_split("1,0", 1) == (1, ["train"])
    with pytest.raises(ExperimentError, match="no demonstration"):
        parse_split("0,0", None)


def test_a_new_class_from_a_spec_folder(tmp_path):
    import yaml

    spec = {"label": "raise", "joints": {
        "LShoulderRoll": {"keyframes": [[0, 10], [0.5, 80], [1, 10]]},
        "LElbowRoll": {"keyframes": [[0, -5], [1, -5]]},
        "RShoulderRoll": {"keyframes": [[0, -10], [0.5, -80], [1, -10]]},
        "RElbowRoll": {"keyframes": [[0, 5], [1, 5]]},
    }}
    (tmp_path / "specs").mkdir()
    (tmp_path / "specs" / "raise.yaml").write_text(yaml.safe_dump(spec))
    out = tmp_path / "raise.npz"
    # the folder's classes are added to the shipped ones
    assert main(["demo", "--specs", str(tmp_path / "specs"), "--label", "raise,fly", "-n", "1", "--out", str(out)]) == 0
    m = read_motions(out)
    assert sorted(m.classes) == ["fly", "raise"]
    mine = m.where(label="raise")
    assert 70 < mine.angles_deg[0, :, 0].max() < 90 and -90 < mine.angles_deg[0, :, 2].min() < -70  # from pixels


def test_all_means_the_classes_of_the_real_data() -> None:
    shipped = ["clap", "dance", "fly", "wave"]
    assert select_labels("all", shipped) == ["dance", "fly", "wave"]
    assert select_labels("all+extra", shipped) == shipped
    assert select_labels("wave, clap", shipped) == ["wave", "clap"]
    with pytest.raises(ExperimentError, match="'jump' is not one of"):
        select_labels("jump", shipped)
