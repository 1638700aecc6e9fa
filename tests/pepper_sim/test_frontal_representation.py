"""The frontal representation: full-circle shoulders and signed elbows from keypoints, in files, retargeted."""

from __future__ import annotations

import numpy as np
import pytest

from pepper_sim.demonstrator import Demonstrator, load_specs
from pepper_sim.demonstrator.generator import generate
from pepper_sim.demonstrator.spec import SPECS_DIR
from pepper_sim.files.motion_file import MotionFileError, Motions, read_motions, write_motions
from pepper_sim.files.pose_angles import (
    KeypointError,
    frontal_picture,
    frontal_to_dataset,
    keypoints_to_columns,
    wrist_above_elbow,
)
from pepper_sim.retarget.frontal import joints_to_columns, picture_deg, planar_to_joints, retarget
from pepper_sim.robot.joints import ARM_JOINTS, limit_arrays
from tests.helpers.keypoints import skeleton


@pytest.mark.parametrize(("sh_r", "el_r", "sh_l", "el_l"), [
    (0, 0, 180, 0), (170, -30, 120, 45), (-60, 40, 135, -90), (30, -100, 10, 150), (90, 90, -120, -20),
])
def test_frontal_columns_are_the_signed_angles_and_fold_to_the_dataset(sh_r, el_r, sh_l, el_l):
    kp = skeleton(sh_r, el_r, sh_l, el_l)[None]
    frontal = keypoints_to_columns(kp, representation="frontal")
    np.testing.assert_allclose(frontal[0, :4], [sh_r, -el_r, -sh_l, el_l], atol=1e-9)
    dataset = keypoints_to_columns(kp)
    np.testing.assert_allclose(frontal_to_dataset(frontal[:, :4]), dataset[:, :4], atol=1e-9)
    np.testing.assert_array_equal(frontal[:, 4:], dataset[:, 4:])
    np.testing.assert_array_equal(wrist_above_elbow(frontal[:, :4]), dataset[:, 4:6] > 50)


def test_hanging_and_raised_arms_differ_only_in_the_frontal_representation():
    hanging, raised = skeleton(0, 0, 0, 0), skeleton(180, 0, 170, 0)
    dataset = keypoints_to_columns(np.stack([hanging, raised]))
    np.testing.assert_allclose(dataset[0, :4], dataset[1, :4], atol=10.0 + 1e-9)  # both read about 0
    frontal = keypoints_to_columns(np.stack([hanging, raised]), representation="frontal")
    np.testing.assert_allclose(frontal[1, :4], [180, 0, -170, 0], atol=1e-9)


def test_frontal_picture_rebuilds_the_keypoints():
    rng = np.random.default_rng(3)
    for sh_r, el_r, sh_l, el_l in rng.uniform(-179, 179, (20, 4)):
        kp = skeleton(sh_r, el_r, sh_l, el_l)
        picture = frontal_picture(keypoints_to_columns(kp[None], representation="frontal")[0, :4], 60, 50)
        for arm, (s, e, w, outward) in enumerate(((2, 3, 4, -1.0), (5, 6, 7, 1.0))):
            image = (kp[[e, w], :2] - kp[s, :2]) * [outward, -1.0]  # outward x, up y
            np.testing.assert_allclose(picture[arm], image, atol=1e-9)


def test_unknown_representation_is_refused():
    with pytest.raises(KeypointError, match="representation"):
        keypoints_to_columns(skeleton(0, 0, 0, 0)[None], representation="polar")


def test_motion_files_keep_the_representation(tmp_path):
    m = Motions.from_sequences([np.array([[170.0, -5, -170, 5]] * 3, np.float32)], ["up"], representation="frontal")
    back = read_motions(write_motions(tmp_path / "m.npz", m))
    assert back.representation == "frontal"
    plain = Motions.from_sequences([m.sequence(0)], ["up"])
    assert read_motions(write_motions(tmp_path / "d.npz", plain)).representation == "dataset"
    with pytest.raises(MotionFileError, match="representation"):
        Motions.concatenate([m, plain])
    with pytest.raises(MotionFileError, match="field 'representation'"):
        Motions.from_sequences([m.sequence(0)], ["up"], representation="polar")


def test_raised_arms_retarget_with_shoulder_pitch_inside_the_limits():
    frontal = np.tile([170.0, -5.0, -170.0, 5.0], (12, 1))
    solution = retarget(frontal, None, 10.0, "frontal")
    q = solution.joints
    limits = limit_arrays()
    assert (q >= limits["lower"]).all() and (q <= limits["upper"]).all()
    for side in "LR":
        assert (q[:, ARM_JOINTS.index(f"{side}ShoulderPitch")] < -1.2).all()  # raised forward and up
    assert solution.picture_error_deg.max() < 1.0 and not solution.out_of_reach.any()
    shown = joints_to_columns(q)  # the dataset's formula cannot tell them from hanging arms ...
    assert np.abs(shown[:, [0, 2]]).max() < 15
    # ... the same joints read back frontal show them overhead
    np.testing.assert_allclose(picture_deg(q, "frontal")[0], frontal, atol=1.0)
    # the dataset's columns of the same picture go down: the flags choose the pose there
    down = planar_to_joints(frontal_to_dataset(frontal), np.zeros(2, bool))
    assert (down[:, ARM_JOINTS.index("LShoulderPitch")] > 1.0).all()


def test_demonstrator_draws_and_reads_arms_over_the_head(tmp_path):
    text = (SPECS_DIR / "fly.yaml").read_text().replace("label: fly", "label: raised_high")
    text = text.replace("[[0, 11], [0.1, 14], [0.4, 76], [0.75, 12], [1, 10]]", "[[0, 170], [1, 170]]")
    text = text.replace("[[0, -13], [0.1, -16], [0.4, -82], [0.75, -16], [1, -14]]", "[[0, -170], [1, -170]]")
    (tmp_path / "raised_high.yaml").write_text(text)
    spec = load_specs(tmp_path)["raised_high"]
    truth = generate(spec, 0, 0)
    assert (np.abs(truth.planar_deg[:, [0, 2]]) > 150).all()
    demonstrator = Demonstrator(seed=0, specs=tmp_path)
    try:
        take = demonstrator.record("raised_high", 1)[0]
        motions = demonstrator.perform("raised_high", 1)
    finally:
        demonstrator.close()
    assert motions.representation == "frontal"
    assert np.median(take.errors_deg) < 2.0
    assert (np.abs(take.columns[:, [0, 2]]) > 140).all()
