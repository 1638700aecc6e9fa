"""Importing the real ICDL 2022 demonstrations and OpenPose JSON folders into Motions."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pepper_sim.errors import PepperSimError
from pepper_sim.files.importers import load_icdl2022, load_openpose, parse_folder_name
from pepper_sim.files.motion_file import read_motions, write_motions
from pepper_sim.files.safe_pickle import load_array_pickle


@pytest.fixture(scope="module")
def icdl(icdl_dir: Path):
    return load_icdl2022(icdl_dir)


def test_icdl_has_all_demonstrations_with_splits(icdl) -> None:
    assert len(icdl) == 90 and icdl.classes == ["dance", "fly", "wave"]
    for label in icdl.classes:
        assert len(icdl.where(label=label, split="train")) == 20
        assert len(icdl.where(label=label, split="test")) == 10
    assert icdl.lengths.min() >= 27 and icdl.lengths.max() <= 33
    assert icdl.fps == 10.0 and icdl.arm_up is not None and icdl.hand_open is not None


def test_icdl_keeps_all_eight_columns_exactly(icdl, icdl_dir: Path) -> None:
    i = int(np.flatnonzero((icdl.labels == "fly") & (icdl.split == "test"))[3])  # fly_23
    raw = load_array_pickle(icdl_dir / "testdata" / "fly_23" / "poses.pkl")
    n = int(icdl.lengths[i])
    assert n == len(raw)
    np.testing.assert_allclose(icdl.sequence(i), raw[:, :4], atol=1e-4)
    assert np.array_equal(icdl.arm_up[i, :n], raw[:, 4:6] == 100)
    assert np.array_equal(icdl.hand_open[i, :n], raw[:, 6:8] == 100)


def test_icdl_round_trips_through_the_motion_file(icdl, tmp_path: Path) -> None:
    back = read_motions(write_motions(tmp_path / "m.npz", icdl))
    for name in ("angles_deg", "lengths", "labels", "arm_up", "hand_open", "split"):
        assert np.array_equal(getattr(back, name), getattr(icdl, name)), name


@pytest.mark.parametrize(("name", "expected"), [("wave_0", ("wave", 0)), ("high-five_12", ("high-five", 12))])
def test_folder_names(name: str, expected: tuple[str, int]) -> None:
    assert parse_folder_name(Path(name)) == expected


@pytest.mark.parametrize("name", ["_3", "12", "wave", "wave_x", "3_wave"])
def test_folder_names_without_label(name: str) -> None:
    with pytest.raises(PepperSimError, match="no label"):
        parse_folder_name(Path(name))


def _person(theta_r: float, theta_l: float, wrist_up: bool = False) -> list[float]:
    """COCO-18 keypoints of a person facing the camera, upper arms raised theta degrees outward, arms straight."""
    kp = np.zeros((18, 3))
    kp[:, 2] = 1.0
    kp[1, :2] = (320, 100)
    kp[2, :2], kp[5, :2] = (270, 100), (370, 100)  # the person's right shoulder is on the image's left
    for sh, el, wr, th, side in ((2, 3, 4, theta_r, -1), (5, 6, 7, theta_l, 1)):
        d = np.array([side * np.sin(np.radians(th)), np.cos(np.radians(th))])
        kp[el, :2] = kp[sh, :2] + 60 * d
        kp[wr, :2] = kp[el, :2] + (np.array([0, -50]) if wrist_up else 50 * d)
    return kp.ravel().tolist()


def _write_frames(folder: Path, frames: list[list[float]]) -> None:
    folder.mkdir(parents=True)
    for i, kp in enumerate(frames):
        doc = {"version": 1.3, "people": [{"person_id": [-1], "pose_keypoints_2d": kp}]}
        (folder / f"clip_{i:012d}_keypoints.json").write_text(json.dumps(doc))


def test_openpose_folder_gives_the_dataset_columns(tmp_path: Path) -> None:
    frames = [_person(th, 2 * th) for th in np.linspace(0, 40, 30)]
    _write_frames(tmp_path / "fly_0", frames)
    m = load_openpose(tmp_path / "fly_0")
    assert m.labels.tolist() == ["fly"] and m.lengths.tolist() == [30] and m.hand_open is None
    seq = m.sequence(0)
    np.testing.assert_allclose(seq[:, 0], np.linspace(0, 40, 30), atol=1e-3)
    np.testing.assert_allclose(seq[:, 2], -np.linspace(0, 80, 30), atol=1e-3)
    np.testing.assert_allclose(seq[:, [1, 3]], 0.0, atol=1e-3)
    assert not m.arm_up.any()


def test_openpose_folder_of_sequences_with_given_label(tmp_path: Path) -> None:
    _write_frames(tmp_path / "a", [_person(10, 10)] * 5)
    _write_frames(tmp_path / "b", [_person(20, 20, wrist_up=True)] * 7)
    m = load_openpose(tmp_path, "wave")
    assert m.labels.tolist() == ["wave", "wave"] and m.lengths.tolist() == [5, 7]
    assert not m.arm_up[0].any() and m.arm_up[1, :7].all()


def test_openpose_missing_keypoint_is_interpolated(tmp_path: Path) -> None:
    frames = [_person(30, 30) for _ in range(5)]
    broken = np.asarray(frames[2]).reshape(18, 3)
    broken[3] = (0.0, 0.0, 0.0)  # right elbow not detected in frame 2
    frames[2] = broken.ravel().tolist()
    _write_frames(tmp_path / "wave_1", frames)
    np.testing.assert_allclose(load_openpose(tmp_path / "wave_1").sequence(0)[:, 0], 30.0, atol=1e-3)


def _hand(spread: float) -> list[float]:
    """OpenPose hand keypoints (21 x 3): fingertips ``spread`` times as far from the wrist as the knuckles."""
    h = np.ones((21, 3))
    h[0, :2] = 0
    h[[5, 9, 13, 17], 1] = 40
    h[[4, 8, 12, 16, 20], 1] = 40 * spread
    return h.ravel().tolist()


def test_openpose_hand_keypoints_fill_hand_open(tmp_path: Path) -> None:
    folder = tmp_path / "dance_0"
    folder.mkdir()
    for i, (right, left) in enumerate([(2.0, 0.8), (0.8, 2.0), (2.0, 2.0)]):
        person = {"pose_keypoints_2d": _person(20, 20), "hand_right_keypoints_2d": _hand(right),
                  "hand_left_keypoints_2d": _hand(left)}
        (folder / f"c_{i}_keypoints.json").write_text(json.dumps({"people": [person]}))
    m = load_openpose(folder)
    # robot-left (column 6) mirrors the person's right hand
    assert m.hand_open[0, :3].tolist() == [[True, False], [False, True], [True, True]]


def test_openpose_frames_in_natural_order(tmp_path: Path) -> None:
    folder = tmp_path / "fly_0"
    folder.mkdir()
    for i in range(12):  # unpadded frame numbers: 10 and 11 must come after 9
        doc = {"people": [{"pose_keypoints_2d": _person(5.0 * i, 0)}]}
        (folder / f"frame_{i}.json").write_text(json.dumps(doc))
    np.testing.assert_allclose(load_openpose(folder).sequence(0)[:, 0], 5.0 * np.arange(12), atol=1e-3)
