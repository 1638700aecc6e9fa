"""`pepper-imitate replay`: a real motion file in, a JSON report and a video out."""

from __future__ import annotations

import json

import imageio.v3 as iio
import numpy as np

from experiments.cli import main
from pepper_sim.importers import load_icdl2022
from pepper_sim.joints import ARM_JOINTS
from pepper_sim.motion_file import Motions, write_motions

ACTION_KEYS = {"label", "safe", "clamped_frames", "peak_velocity_ratio", "peak_force_ratio", "self_collisions",
               "tracking_rms_deg"}


def test_replay_writes_report_and_video(tmp_path, icdl_dir, capsys) -> None:
    data = load_icdl2022(icdl_dir).where(split="train")
    first_wave = int(np.flatnonzero(data.labels == "wave")[0])
    calm = Motions.from_sequences([np.tile([20.0, -20.0, -20.0, 20.0], (8, 1)).astype(np.float32)], ["calm"],
                                  arm_up=[np.zeros((8, 2), dtype=bool)])
    motions = Motions.concatenate([data.select([first_wave]), calm])
    path = write_motions(tmp_path / "m.npz", motions)
    report, video = tmp_path / "safety.json", tmp_path / "out.gif"
    code = main(["replay", str(path), "--report", str(report), "--video", str(video), "--width", "64",
                 "--height", "48", "--video-fps", "2"])
    assert code == 0
    doc = json.loads(report.read_text())
    assert [a["label"] for a in doc["actions"]] == ["wave", "calm"]
    for action in doc["actions"]:
        assert set(action) >= ACTION_KEYS
        assert set(action["clamped_frames"]) == set(ARM_JOINTS) == set(action["tracking_rms_deg"])
    wave, still = doc["actions"]
    assert wave["safe"] is False and sum(wave["clamped_frames"].values()) > 0  # real elbows pass 89.5 deg
    assert sum(still["clamped_frames"].values()) == 0
    assert doc["summary"]["safe_fraction"] == sum(a["safe"] for a in doc["actions"]) / 2
    frames = iio.imread(video, index=None)
    assert frames.shape[1:3] == (48, 64) and frames.shape[0] >= 2 * 3
    assert "safe fraction" in capsys.readouterr().out


def test_replay_selects_a_label_and_uses_the_class_majority(tmp_path) -> None:
    up = np.tile([60.0, -60.0, -10.0, 10.0], (6, 1)).astype(np.float32)
    train = Motions.from_sequences([up, up], ["wave", "fly"],
                                   arm_up=[np.tile([True, False], (6, 1)), np.zeros((6, 2), dtype=bool)])
    sample = Motions.from_sequences([up, up], ["wave", "fly"])  # generated: no flags
    train_path, sample_path = write_motions(tmp_path / "t.npz", train), write_motions(tmp_path / "s.npz", sample)
    report = tmp_path / "r.json"
    assert main(["replay", str(sample_path), "--label", "wave", "--arm-up-from", str(train_path),
                 "--report", str(report)]) == 0
    doc = json.loads(report.read_text())
    assert [a["label"] for a in doc["actions"]] == ["wave"] and doc["summary"]["actions"] == 1
    video = tmp_path / "head.mp4"
    assert main(["replay", str(sample_path), "--label", "fly", "--camera", "head", "--video", str(video),
                 "--width", "32", "--height", "24", "--video-fps", "2"]) == 0
    assert iio.imread(video, plugin="FFMPEG", index=None).shape[1:] == (24, 32, 3)


def test_bad_input_exits_2_naming_the_file(tmp_path, capsys) -> None:
    missing = tmp_path / "none.npz"
    assert main(["replay", str(missing)]) == 2
    assert "none.npz" in capsys.readouterr().err
    broken = tmp_path / "broken.npz"
    np.savez(broken, angles_deg=np.zeros((1, 3, 4), dtype=np.float64), lengths=np.array([3]),
             labels=np.array(["x"]), fps=np.float64(10))
    assert main(["replay", str(broken)]) == 2
    err = capsys.readouterr().err
    assert "broken.npz" in err and "angles_deg" in err
    good = write_motions(tmp_path / "g.npz", Motions.from_sequences([np.zeros((3, 4), np.float32)], ["x"]))
    assert main(["replay", str(good), "--video", str(tmp_path / "v.avi")]) == 2
    assert "suffix" in capsys.readouterr().err
