"""Class specs (YAML) and the seeded parametric generator of the synthetic demonstrator."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from pepper_sim.demonstrator.generator import BLOCK, generate, smooth_keyframes, stratified_draws
from pepper_sim.demonstrator.spec import SPECS_DIR, SpecError, load_spec, load_specs, parse_spec

MINIMAL = {
    "label": "raise",
    "frames": [27, 33],
    "joints": {
        "LShoulderRoll": {"keyframes": [[0, 10], [0.5, 80], [1, 10]], "offset": [-5, 5]},
        "LElbowRoll": {"keyframes": [[0, -5], [1, -5]]},
        "RShoulderRoll": {"keyframes": [[0, -10], [1, -10]]},
        "RElbowRoll": {"keyframes": [[0, 5], [1, 5]], "sine": {"amplitude": [2, 4], "periods": 2}},
    },
}


def test_shipped_specs_cover_the_paper_classes_and_more():
    specs = load_specs()
    assert {"wave", "dance", "fly"} <= set(specs)
    assert len(specs) >= 4
    assert all(s.frames == (27, 33) for s in specs.values())


def test_a_new_class_is_a_yaml_file(tmp_path):
    (tmp_path / "raise.yaml").write_text(yaml.safe_dump(MINIMAL))
    spec = load_specs(tmp_path)["raise"]
    perf = generate(spec, seed=0, index=0)
    assert 27 <= len(perf.planar_deg) <= 33
    # the raise peaks mid-sequence near 80 degrees (offset within +-5, small noise)
    assert 70 <= perf.planar_deg[:, 0].max() <= 90
    assert perf.planar_deg[0, 0] < 25


@pytest.mark.parametrize(("path", "value", "field"), [
    (("joints", "LElbowRoll", "offset"), [5, -5], "joints.LElbowRoll.offset"),
    (("joints", "LElbowRoll", "keyframes"), [[0.2, 1], [1, 2]], "keyframes"),
    (("frames",), [40, 30], "frames"),
    (("joints", "LElbowRoll", "wobble"), 3, "wobble"),
    (("noise_deg",), -1, "noise_deg"),
    (("label",), "", "label"),
])
def test_bad_specs_name_the_field(path, value, field):
    doc = yaml.safe_load(yaml.safe_dump(MINIMAL))
    node = doc
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(SpecError, match=field):
        parse_spec(doc, "bad.yaml")


def test_missing_joint_and_duplicate_label(tmp_path):
    doc = yaml.safe_load(yaml.safe_dump(MINIMAL))
    del doc["joints"]["RElbowRoll"]
    with pytest.raises(SpecError, match="joints"):
        parse_spec(doc, "x.yaml")
    (tmp_path / "a.yaml").write_text(yaml.safe_dump(MINIMAL))
    (tmp_path / "b.yaml").write_text(yaml.safe_dump(MINIMAL))
    with pytest.raises(SpecError, match=r"b\.yaml.*already defined"):
        load_specs(tmp_path)
    (tmp_path / "c.yaml").write_text("label: [unclosed")
    with pytest.raises(SpecError, match=r"c\.yaml"):
        load_spec(tmp_path / "c.yaml")


def test_keyframes_interpolate_smoothly():
    keys = ((0.0, 0.0), (0.5, 10.0), (1.0, 0.0))
    v = smooth_keyframes(keys, np.array([0.0, 0.25, 0.5, 0.75, 1.0, 1.5]))
    np.testing.assert_allclose(v, [0, 5, 10, 5, 0, 0])


def test_same_seed_same_demo_and_seeds_differ():
    spec = load_specs()["wave"]
    a, b = generate(spec, 3, 7), generate(spec, 3, 7)
    np.testing.assert_array_equal(a.columns, b.columns)
    c = generate(spec, 4, 7)
    assert a.columns.shape != c.columns.shape or not np.allclose(a.columns, c.columns)


def test_stratified_draws_cover_every_stratum_of_a_block():
    spec = load_specs()["dance"]
    draws = [stratified_draws(spec, 0, i) for i in range(BLOCK)]
    for name in draws[0]:
        strata = sorted(int(d[name] * BLOCK) for d in draws)
        assert strata == list(range(BLOCK)), name


def test_speed_variability_and_styles_per_block():
    spec = load_specs()["dance"]
    perfs = [generate(spec, 1, i) for i in range(2 * BLOCK)]
    lengths = {len(p.planar_deg) for p in perfs}
    assert min(lengths) == 27 and max(lengths) == 33
    # exactly one "reach" demonstration per block: its left shoulder mean is far above the others'
    means = np.array([p.planar_deg[:, 0].mean() for p in perfs])
    for block in (means[:BLOCK], means[BLOCK:]):
        top = np.sort(block)
        assert top[-1] - top[-2] > 5


def test_repeated_camera_frames_and_hand_chain():
    spec = load_specs()["wave"]
    perfs = [generate(spec, 0, i) for i in range(BLOCK)]
    repeats = np.mean([np.mean(p.image_index[1:] == p.image_index[:-1]) for p in perfs])
    assert 0.15 < repeats < 0.4  # the real camera repeats ~28 % of its frames
    for p in perfs:
        same = p.image_index[1:] == p.image_index[:-1]
        np.testing.assert_array_equal(p.columns[1:][same], p.columns[:-1][same])
    open_share = np.mean(np.concatenate([p.hand_open[:, 0] for p in perfs]))
    assert abs(open_share - spec.hand_open_fraction) < 0.2


def test_ground_truth_columns_are_within_the_joint_stops():
    spec = load_specs()["fly"]
    p = generate(spec, 0, 0)
    assert spec.shoulder_stop == 90  # its keyframes stay below horizontal: so do its variations
    assert np.all(p.planar_deg[:, 1] <= 0) and np.all(p.planar_deg[:, 3] >= 0)
    assert np.all(np.abs(p.hinge_deg[:, [0, 2]]) <= 90)
    # fly: arms flap up to about horizontal and down again
    assert p.planar_deg[:, 0].max() > 55 and p.planar_deg[:, 0].min() < 25


def test_specs_dir_is_packaged():
    assert (SPECS_DIR / "wave.yaml").is_file()


def test_every_shipped_class_is_distinct_under_its_own_intervals():
    """Intervals fit on 20 generated demos per class accept held-out demos of that class only (4+ classes)."""
    from evaluation.intervals import Intervals
    from pepper_sim.files.motion_file import Motions

    specs = load_specs()
    fit, held = [], []
    for label, spec in specs.items():
        perfs = [generate(spec, 2, i) for i in range(2 * BLOCK)]
        seqs = [p.planar_deg.astype(np.float32) for p in perfs]
        fit.append(Motions.from_sequences(seqs[:BLOCK], [label] * BLOCK))
        held.append(Motions.from_sequences(seqs[BLOCK:], [label] * BLOCK))
    train = Motions.concatenate(fit)
    intervals = Intervals.fit(train.angles_deg, train.lengths, train.labels)
    for h in held:
        label = h.classes[0]
        assert intervals.sample_accuracy(label, h.angles_deg, h.lengths, "medium") >= 0.8, label
        for other in specs:
            if other != label:
                assert intervals.sample_accuracy(other, h.angles_deg, h.lengths, "medium") == 0.0, (label, other)
