"""`pepper-imitate replay`: a real motion file in, a JSON report and a video out."""

from __future__ import annotations

import json

import imageio.v3 as iio
import numpy as np
import pytest

from experiments.cli import main
from pepper_sim.files.importers import load_icdl2022
from pepper_sim.files.motion_file import Motions, write_motions
from pepper_sim.robot.joints import ARM_JOINTS

ACTION_KEYS = {"label", "safe", "clamped_frames", "peak_velocity_ratio", "peak_force_ratio", "self_collisions",
               "tracking_rms_deg", "max_clamp_deg", "max_picture_error_deg", "picture_rms_deg"}


def test_replay_measured_real_demos_pass_the_real_intervals(tmp_path, icdl_dir) -> None:
    """The 60 real training demonstrations, 3D retargeting: the measured motion file keeps N, labels, lengths,
    fps and split, and passes the real training intervals at medium (planar retargeting: dance 0.00, wave 0.15)."""
    from evaluation.intervals import Intervals
    from pepper_sim.files.motion_file import read_motions

    data = load_icdl2022(icdl_dir)
    path = write_motions(tmp_path / "real.npz", data)
    report, measured = tmp_path / "r.json", tmp_path / "measured.npz"
    assert main(["replay", str(path), "--split", "train", "--measured", str(measured), "--report", str(report)]) == 0
    train = data.where(split="train")
    shown = read_motions(measured)
    assert len(shown) == len(train) and shown.fps == train.fps
    np.testing.assert_array_equal(shown.labels, train.labels)
    np.testing.assert_array_equal(shown.lengths, train.lengths)
    np.testing.assert_array_equal(shown.split, train.split)
    assert shown.arm_up is not None
    intervals = Intervals.fit(train.angles_deg, train.lengths, train.labels)
    for label in train.classes:
        mine = shown.where(label=label)
        assert intervals.sample_accuracy(label, mine.angles_deg, mine.lengths, "medium") >= 0.9, label
    doc = json.loads(report.read_text())
    assert doc["retarget"] == "3d"
    for action in doc["actions"]:
        assert set(action) >= ACTION_KEYS and action["max_clamp_deg"] == 0.0 and action["safe"]
    errors = np.array([a["picture_rms_deg"] for a in doc["actions"]])
    assert np.median(errors) < 0.5 and doc["summary"]["picture_error_deg"]["p95"] < 3.0


def test_replay_writes_report_and_video(tmp_path, icdl_dir, capsys) -> None:
    data = load_icdl2022(icdl_dir).where(split="train")
    first_wave = int(np.flatnonzero(data.labels == "wave")[0])
    calm = Motions.from_sequences([np.tile([20.0, -20.0, -20.0, 20.0], (8, 1)).astype(np.float32)], ["calm"],
                                  arm_up=[np.zeros((8, 2), dtype=bool)])
    motions = Motions.concatenate([data.select([first_wave]), calm])
    path = write_motions(tmp_path / "m.npz", motions)
    report, video = tmp_path / "safety.json", tmp_path / "out.gif"
    code = main(["replay", str(path), "--report", str(report), "--video", str(video), "--width", "64",
                 "--height", "48", "--video-fps", "2", "--retarget", "planar"])
    assert code == 0
    doc = json.loads(report.read_text())
    assert doc["retarget"] == "planar"
    assert [a["label"] for a in doc["actions"]] == ["wave", "calm"]
    for action in doc["actions"]:
        assert set(action) >= ACTION_KEYS
        assert set(action["clamped_frames"]) == set(ARM_JOINTS) == set(action["tracking_rms_deg"])
    wave, still = doc["actions"]
    assert wave["safe"] is False and sum(wave["clamped_frames"].values()) > 0  # real elbows pass 89.5 deg
    assert wave["max_clamp_deg"] > 30 and wave["max_picture_error_deg"] > 30
    assert sum(still["clamped_frames"].values()) == 0
    assert doc["summary"]["safe_fraction"] == sum(a["safe"] for a in doc["actions"]) / 2
    frames = iio.imread(video, index=None)
    assert frames.shape[1:3] == (48, 64) and frames.shape[0] >= 2 * 3
    assert (frames[:, 6:10, 6:20] > 240).mean() > 0.2  # every frame carries its caption box (sequence, label, safe)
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


def test_index_takes_a_list_in_its_order(tmp_path, capsys) -> None:
    seqs = [np.tile(np.float32([10.0 * k, -20.0, -20.0, 20.0]), (4, 1)) for k in range(1, 5)]
    path = write_motions(tmp_path / "m.npz", Motions.from_sequences(seqs, ["wave", "fly", "dance", "clap"]))
    report = tmp_path / "r.json"
    assert main(["replay", str(path), "--index", "2,0,3", "--report", str(report)]) == 0
    assert [a["label"] for a in json.loads(report.read_text())["actions"]] == ["dance", "wave", "clap"]
    capsys.readouterr()
    for bad, says in (("1,4", "4 is not in 0..3"), ("1,1", "1 is given twice")):
        assert main(["replay", str(path), "--index", bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"--index: {says}" in err[0]
    with pytest.raises(SystemExit) as info:
        main(["replay", str(path), "--index", "1,x"])
    assert info.value.code == 2 and "integers separated by commas" in capsys.readouterr().err


def test_replay_of_frontal_motions_reports_the_picture_error_per_class(tmp_path) -> None:
    """Arms raised over the head and a forearm folding in a frontal motion file: the robot shows the picture."""
    t = np.linspace(0.0, 1.0, 30)[:, None]
    up = np.hstack([20 + 150 * t, -10 + 0 * t, -20 - 150 * t, 10 + 0 * t])
    fold = np.hstack([80 + 0 * t, -20 - 80 * t, -15 + 0 * t, 8 + 0 * t])
    motions = Motions.from_sequences([up.astype(np.float32), fold.astype(np.float32)], ["up", "fold"],
                                     representation="frontal")
    path = write_motions(tmp_path / "frontal.npz", motions)
    report, measured = tmp_path / "r.json", tmp_path / "m.npz"
    assert main(["replay", str(path), "--report", str(report), "--measured", str(measured)]) == 0
    summary = json.loads(report.read_text())["summary"]
    assert set(summary["executed_picture"]) == {"up", "fold"}
    assert all(p["median_pct"] < 5.0 for p in summary["executed_picture"].values())
    from pepper_sim.files.motion_file import read_motions

    shown = read_motions(measured)
    assert shown.representation == "frontal" and shown.angles_deg[0, -1, 0] > 150  # the arm overhead, read back
