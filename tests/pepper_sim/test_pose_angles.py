"""Keypoints -> the dataset's 8 columns, with the ICDL 2022 dataset README's formulas, missing points interpolated."""

from __future__ import annotations

import numpy as np
import pytest

from pepper_sim.files.pose_angles import KeypointError, hand_open, keypoints_to_columns
from tests.helpers.keypoints import skeleton


@pytest.mark.parametrize(("sh_r", "el_r", "sh_l", "el_l"), [
    (0, 0, 0, 0), (90, 0, 45, 0), (30, 60, 60, 30), (75, 120, 10, 150), (45, 90, 80, 170),
])
def test_known_angles_give_the_readme_columns(sh_r: float, el_r: float, sh_l: float, el_l: float) -> None:
    cols = keypoints_to_columns(skeleton(sh_r, el_r, sh_l, el_l)[None])
    # a0 = angle(neck-2-3) - 90 = sh_r; col1 = -(180 - e1) = -bend; a2 = -sh_l; col3 = bend
    np.testing.assert_allclose(cols[0, :4], [sh_r, -el_r, -sh_l, el_l], atol=1e-9)


def test_arm_direction_columns() -> None:
    up = skeleton(90, 120, 20, 30)  # right forearm turned up past horizontal, left one still down
    cols = keypoints_to_columns(up[None])
    assert cols[0, 4] == 100 and cols[0, 5] == 0 and cols[0, 6] == cols[0, 7] == 0


def test_body25_matches_coco18() -> None:
    frames = np.stack([skeleton(30, 40, 50, 60), skeleton(35, 45, 55, 65)])
    body25 = np.stack([skeleton(30, 40, 50, 60, k=25), skeleton(35, 45, 55, 65, k=25)])
    np.testing.assert_array_equal(keypoints_to_columns(frames), keypoints_to_columns(body25, "body25"))


def test_missing_keypoints_are_interpolated_over_time() -> None:
    frames = np.stack([skeleton(a, 0, 20, 0) for a in (10, 20, 30, 40, 50)])
    true = keypoints_to_columns(frames)
    broken = frames.copy()
    broken[2, 3] = 0.0  # right elbow lost in the middle frame
    broken[0, 7] = 0.0  # left wrist lost in the first frame
    got = keypoints_to_columns(broken)
    np.testing.assert_allclose(got[[0, 1, 3, 4]], true[[0, 1, 3, 4]], atol=1e-9)
    assert abs(got[2, 0] - 30) < 1.0  # the elbow's position is interpolated between 20 and 40 degrees
    plain_zero = -90.0  # what the dataset's "angle set to 0" rule would have given
    assert abs(got[2, 0] - plain_zero) > 100


def test_keypoint_missing_everywhere_is_an_error() -> None:
    frames = np.stack([skeleton(10, 0, 20, 0)] * 3)
    frames[:, 6, 2] = 0.0
    with pytest.raises(KeypointError, match="left elbow"):
        keypoints_to_columns(frames)


@pytest.mark.parametrize(("kp", "layout", "match"), [
    (np.zeros((3, 25, 3)), "coco18", "shape"),
    (np.zeros((3, 18, 2)), "coco18", "shape"),
    (np.zeros((0, 18, 3)), "coco18", "empty"),
    (np.full((2, 18, 3), np.nan), "coco18", "non-finite"),
    (np.zeros((2, 18, 3)), "mpi15", "layout"),
])
def test_bad_keypoints(kp: np.ndarray, layout: str, match: str) -> None:
    with pytest.raises(KeypointError, match=match):
        keypoints_to_columns(kp, layout)


def test_hand_open_and_fist() -> None:
    def hand(spread: float) -> np.ndarray:
        h = np.ones((21, 3))
        h[0, :2] = 0
        for base in (5, 9, 13, 17):
            h[base, :2] = (base, 40)
        for tip in (4, 8, 12, 16, 20):
            h[tip, :2] = (tip, 40 * spread)
        return h
    hands = np.stack([hand(2.0), hand(0.9)])
    assert hand_open(hands).tolist() == [True, False]
    both = np.stack([np.stack([hand(2.0), hand(0.9)])] * 1)
    cols = keypoints_to_columns(skeleton(0, 0, 0, 0)[None], hands=both)
    assert cols[0, 6] == 100 and cols[0, 7] == 0
