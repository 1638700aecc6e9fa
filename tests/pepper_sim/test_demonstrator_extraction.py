"""Rendering the demonstrator and reading its angles back from the pixels (real MuJoCo scene, real OpenCV)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from pepper_sim.demonstrator import Demonstrator, SpecError
from pepper_sim.demonstrator.generator import generate
from pepper_sim.demonstrator.markers import detect
from pepper_sim.demonstrator.skeleton import MARKERS, pose_to_qpos
from pepper_sim.files.pose_angles import KeypointError, keypoints_to_columns

# Occlusion stress classes (not shipped): an arm sweeping across the chest in front of the neck and
# the other shoulder, and a deep clap where the forearms and hands cross each other.
CROSS = {
    "label": "cross", "frames": [30, 30], "noise_deg": 0.5, "hand_open": {"fraction": 1.0},
    "joints": {
        "LShoulderRoll": {"keyframes": [[0, 10], [1, 10]]},
        "LElbowRoll": {"keyframes": [[0, -20], [1, -20]]},
        "RShoulderRoll": {"keyframes": [[0, -10], [0.5, 85], [1, -10]]},
        "RElbowRoll": {"keyframes": [[0, 5], [0.5, 40], [1, 5]]},
    },
}
DEEP_CLAP = {
    "label": "deepclap", "frames": [30, 30], "noise_deg": 0.5, "hand_open": {"fraction": 1.0},
    "forearm": {"L": "lowered", "R": "lowered"},
    "joints": {
        "LShoulderRoll": {"keyframes": [[0, 16], [1, 16]]},
        "LElbowRoll": {"keyframes": [[0, -75], [0.25, -100], [0.5, -75], [0.75, -100], [1, -75]]},
        "RShoulderRoll": {"keyframes": [[0, -16], [1, -16]]},
        "RElbowRoll": {"keyframes": [[0, 75], [0.25, 100], [0.5, 75], [0.75, 100], [1, 75]]},
    },
}


@pytest.fixture(scope="module")
def demonstrator():
    d = Demonstrator(seed=0)
    yield d
    d.close()


@pytest.fixture(scope="module")
def takes(demonstrator):
    return {label: demonstrator.record(label, 3) for label in demonstrator.classes}


def test_extraction_error_meets_the_goal_for_every_class(takes):
    for label, ts in takes.items():
        err = np.concatenate([t.errors_deg for t in ts])
        assert np.median(err) <= 2.0, label
        assert np.percentile(err, 95) <= 5.0, label


def test_arm_up_and_hand_open_read_from_the_image(takes):
    for label, ts in takes.items():
        cols = np.concatenate([t.columns for t in ts])
        truth = np.concatenate([t.truth.columns for t in ts])
        assert np.mean(cols[:, 4:6] == truth[:, 4:6]) >= 0.95, label
        assert np.mean(cols[:, 6:8] == truth[:, 6:8]) >= 0.85, label
    wave = np.concatenate([t.columns for t in takes["wave"]])
    assert wave[:, 4].mean() > 50 and wave[:, 5].mean() < 10  # one arm up


@pytest.mark.parametrize("doc", [CROSS, DEEP_CLAP], ids=["cross", "deepclap"])
def test_partial_occlusion(tmp_path, doc):
    """Markers hidden by an arm crossing the body or the other hand: the goal still holds."""
    (tmp_path / f"{doc['label']}.yaml").write_text(yaml.safe_dump(doc))
    d = Demonstrator(seed=0, specs=tmp_path)
    try:
        ts = d.record(doc["label"], 2)
    finally:
        d.close()
    conf = np.concatenate([t.keypoints[:, 1:8, 2] for t in ts])
    assert np.mean(conf == 0) > 0.01 and np.mean((conf > 0) & (conf < 0.9)) > 0.01  # really (partly) hidden
    err = np.concatenate([t.errors_deg for t in ts])
    assert np.median(err) <= 2.0
    assert np.percentile(err, 95) <= 5.0


def test_angles_come_from_the_pixels(demonstrator):
    truth = generate(demonstrator.specs["wave"], 0, 0)
    frames = demonstrator.stage.render(pose_to_qpos(truth.hinge_deg, truth.hand_open))
    base = keypoints_to_columns(*_body_hands(frames))
    shifted = frames.copy()
    colour = np.array(MARKERS["r_wrist"][2], dtype=np.uint8)
    mask = np.all(frames[5] == colour, axis=2)
    assert mask.sum() > 20
    shifted[5][mask] = frames[5][0, 0]  # erase the wrist marker ...
    ys, xs = np.nonzero(mask)
    shifted[5][ys, np.clip(xs + 6, 0, frames.shape[2] - 1)] = colour  # ... and paint it 6 px to the right
    moved = keypoints_to_columns(*_body_hands(shifted))
    assert abs(moved[5, 1] - base[5, 1]) > 3  # the left elbow column follows the pixels
    np.testing.assert_array_equal(np.delete(moved, 5, axis=0), np.delete(base, 5, axis=0))
    blank = frames.copy()
    blank[:] = frames[0, 0, 0]
    with pytest.raises(KeypointError, match="neck"):
        keypoints_to_columns(*_body_hands(blank))


def _body_hands(frames):
    body, hands = detect(frames)
    return body, "coco18", hands


def test_perform_returns_motions_and_is_deterministic(demonstrator):
    m = Demonstrator(seed=5).perform("dance", 2)
    again = Demonstrator(seed=5)
    first, second = again.perform("dance", 1), again.perform("dance", 1)
    assert m.classes == ["dance"] and m.fps == 10.0 and len(m) == 2
    assert m.arm_up is not None and m.hand_open is not None
    np.testing.assert_array_equal(m.angles_deg[0, : m.lengths[0]], first.angles_deg[0, : first.lengths[0]])
    np.testing.assert_array_equal(m.angles_deg[1, : m.lengths[1]], second.angles_deg[0, : second.lengths[0]])
    other = Demonstrator(seed=6).perform("dance", 1)
    assert other.lengths[0] != m.lengths[0] or not np.allclose(other.angles_deg[0], m.angles_deg[0])


def test_bad_requests(demonstrator):
    with pytest.raises(SpecError, match="label"):
        demonstrator.perform("juggle")
    with pytest.raises(SpecError, match="'n'"):
        demonstrator.perform("wave", 0)
    with pytest.raises(SpecError, match="seed"):
        Demonstrator(seed=-1)


def test_the_figure_stands_in_the_clear_area_and_only_it_has_marker_colours(demonstrator):
    import mujoco

    from pepper_sim.demonstrator.markers import label_image
    from pepper_sim.demonstrator.skeleton import FIGURE_GROUP

    stage = demonstrator.stage
    neck = stage.data.xpos[mujoco.mj_name2id(stage.model, mujoco.mjtObj.mjOBJ_BODY, "demo_human")]
    assert 1.2 <= neck[0] <= 2.5 and abs(neck[1]) < 1.0
    arms_down = stage.render(pose_to_qpos(np.zeros((2, 4)), np.array([[True, False], [False, True]])))
    assert set(np.unique(label_image(arms_down[:1])).tolist()) >= set(range(len(MARKERS) + 1)) - {
        list(MARKERS).index("l_tip")}  # every marker is seen (a fist may hide its fingertip)
    body, hands = detect(arms_down)
    np.testing.assert_array_equal(keypoints_to_columns(body, "coco18", hands)[:, 6:8], [[100, 0], [0, 100]])
    option = mujoco.MjvOption()
    option.geomgroup[FIGURE_GROUP] = 0
    stage.renderer.update_scene(stage.data, camera=stage.camera, scene_option=option)
    empty = stage.renderer.render()
    assert np.all(label_image(empty[None]) == len(MARKERS))  # the scene alone has no marker-coloured pixel
