"""The spec format: a user's folder added to the shipped specs, every bad value named, shoulders over the head,
today's specs giving today's demonstrations, the template a preview draws."""

from __future__ import annotations

import copy
import hashlib

import numpy as np
import pytest
import yaml

from pepper_sim.demonstrator import Demonstrator
from pepper_sim.demonstrator.generator import generate, template
from pepper_sim.demonstrator.preview import contact_sheet, write_sheet
from pepper_sim.demonstrator.spec import SPECS_DIR, SpecError, load_specs, parse_spec

ARMS_UP = {
    "label": "mine",
    "description": "both arms raised straight up and held",
    "joints": {
        "LShoulderRoll": {"keyframes": [[0, 10], [0.3, 170], [1, 170]], "offset": [-5, 5]},
        "LElbowRoll": {"keyframes": [[0, -5], [1, -5]]},
        "RShoulderRoll": {"keyframes": [[0, -10], [0.3, -170], [1, -170]], "offset": [-5, 5]},
        "RElbowRoll": {"keyframes": [[0, 5], [1, 5]]},
    },
}
# Digest of the person's performance (the figure's hinge angles, hands, camera repeats) of the four classes that
# shipped before the spec format grew, seeds 0-1, demonstrations 0-29, as measured on the code before the change:
# a spec written for that format performs exactly the demonstrations it performed then. (The columns read from it
# are now the frontal representation, `pepper_sim.files.pose_angles`, so they are not part of the digest.)
PRE_FORMAT_DIGEST = "7820ab5f01a33d5154b9a3528dcc350ea1d68eb546791d6be2fd6f36bd7c184b"


def _folder(tmp_path, *docs, name="specs"):
    folder = tmp_path / name
    folder.mkdir()
    for i, doc in enumerate(docs):
        (folder / f"{i}_{doc['label'] if isinstance(doc, dict) else 'x'}.yaml").write_text(
            doc if isinstance(doc, str) else yaml.safe_dump(doc))
    return folder


def test_specs_of_the_former_format_perform_the_same_demonstrations():
    specs = load_specs()
    h = hashlib.sha256()
    for label in ("wave", "dance", "fly", "clap"):
        for seed in (0, 1):
            for i in range(30):
                p = generate(specs[label], seed, i)
                for a in (p.hinge_deg, p.hand_open, p.image_index):
                    h.update(np.ascontiguousarray(a).tobytes())
    assert h.hexdigest() == PRE_FORMAT_DIGEST


def test_a_users_folder_is_added_to_the_shipped_specs(tmp_path):
    specs = load_specs(_folder(tmp_path, ARMS_UP))
    shipped = load_specs()
    assert list(specs) == [*shipped, "mine"]
    d = Demonstrator(seed=0, specs=tmp_path / "specs")
    assert "wave" in d.classes and "mine" in d.classes


def test_a_label_clash_names_both_files(tmp_path):
    clash = copy.deepcopy(ARMS_UP) | {"label": "wave"}
    folder = _folder(tmp_path, clash)
    with pytest.raises(SpecError, match=rf"0_wave\.yaml: field 'label': 'wave' is already defined by "
                                        rf".*{SPECS_DIR.name}/wave\.yaml"):
        load_specs(folder)


def test_a_folder_without_specs_and_a_missing_folder(tmp_path):
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "notes.txt").write_text("label: x")
    with pytest.raises(SpecError, match=r"empty: field 'specs': .* holds no \*\.yaml class spec"):
        load_specs(tmp_path / "empty")
    with pytest.raises(SpecError, match="is not a folder of class specs"):
        load_specs(tmp_path / "nowhere")


def test_arms_over_the_head_are_performed_not_clipped(tmp_path):
    spec = parse_spec(ARMS_UP, "mine.yaml")
    assert spec.shoulder_stop == 180
    p = generate(spec, 0, 0)
    assert p.hinge_deg[-5:, 0].min() > 160 and p.hinge_deg[-5:, 2].min() > 160  # the figure's both shoulders
    d = Demonstrator(seed=0, specs=_folder(tmp_path, ARMS_UP))
    try:
        take = d.take(template(d.specs["mine"]))
    finally:
        d.close()
    kp = take.keypoints[-1]  # image y grows downwards: both wrists (4, 7) well above their shoulders (2, 5)
    assert kp[4, 1] < kp[2, 1] - 40 and kp[7, 1] < kp[5, 1] - 40
    assert kp[4, 2] > 0 and kp[7, 2] > 0  # seen in the frame


def test_the_shoulder_stop_default_keeps_former_specs_below_horizontal():
    doc = copy.deepcopy(ARMS_UP)
    doc["joints"]["LShoulderRoll"] = {"keyframes": [[0, 80], [1, 85]], "offset": [10, 20]}
    doc["joints"]["RShoulderRoll"] = {"keyframes": [[0, -80], [1, -85]], "offset": [-20, -10]}
    below = generate(parse_spec(doc, "a.yaml"), 0, 0)
    assert np.abs(below.hinge_deg[:, [0, 2]]).max() == 90  # the variations stop at horizontal, as they always did
    above = generate(parse_spec(doc | {"shoulder_stop": 180}, "a.yaml"), 0, 0)
    assert np.abs(above.hinge_deg[:, [0, 2]]).max() > 95
    doc["joints"]["LShoulderRoll"]["keyframes"] = [[0, 80], [1, 130]]  # an explicit stop bounds the keyframes
    with pytest.raises(SpecError, match=r"a\.yaml: field 'joints\.LShoulderRoll\.keyframes\[1\]': \[1, 130\] has "
                                        r"an angle outside \[-120, 120\]"):
        parse_spec(doc | {"shoulder_stop": 120}, "a.yaml")


def _with(path, value):
    doc = copy.deepcopy(ARMS_UP)
    node = doc
    for key in path[:-1]:
        node = node[key]
    if value is _DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return doc


_DELETE = object()
_J = ("joints", "LShoulderRoll")
BAD = [  # (path, value, the field and value the message names)
    (("label",), "Wave!", "field 'label': 'Wave!'"),
    (("label",), 3, "field 'label': 3"),
    (("description",), ["a"], "field 'description': ['a']"),
    (("frames",), [1, 30], "field 'frames': [1, 30]"),
    (("frames",), [27.5, 30], "field 'frames': [27.5, 30]"),
    (("frames",), "27-33", "field 'frames': '27-33'"),
    (("time_shift",), 0.6, "field 'time_shift': 0.6"),
    (("repeat_prob",), 1.0, "field 'repeat_prob': 1.0"),
    (("noise_deg",), -1, "field 'noise_deg': -1"),
    (("noise_deg",), True, "field 'noise_deg': True"),
    (("hand_open",), {"fraction": 1.5}, "field 'hand_open.fraction': 1.5"),
    (("hand_open",), {"mean_run": 0}, "field 'hand_open.mean_run': 0"),
    (("hand_open",), {"open": 1}, "field 'hand_open.open': 1"),
    (("hand_open",), 0.5, "field 'hand_open': 0.5"),
    (("forearm",), {"L": "up", "R": "raised"}, "field 'forearm.L': 'up'"),
    (("forearm",), "raised", "field 'forearm': 'raised'"),
    (("shoulder_stop",), 200, "field 'shoulder_stop': 200"),
    (("shoulder_stop",), 45, "field 'shoulder_stop': 45"),
    (("joints",), [], "field 'joints': []"),
    (("joints", "RElbowRoll"), _DELETE, "field 'joints.RElbowRoll': None is missing"),
    (("joints", "LWrist"), {"keyframes": [[0, 1], [1, 1]]}, "field 'joints.LWrist'"),
    ((*_J, "keyframes"), [[0, 10], [1, 190]], "field 'joints.LShoulderRoll.keyframes[1]': [1, 190]"),
    ((*_J, "keyframes"), [[0, 10], [1.5, 10]], "field 'joints.LShoulderRoll.keyframes[1]': [1.5, 10]"),
    ((*_J, "keyframes"), [[0, 10], [0.5, 10]], "field 'joints.LShoulderRoll.keyframes': [[0, 10], [0.5, 10]]"),
    ((*_J, "keyframes"), [[0, "up"], [1, 10]], "field 'joints.LShoulderRoll.keyframes[0]': [0, 'up']"),
    ((*_J, "keyframes"), [], "field 'joints.LShoulderRoll.keyframes': []"),
    (("joints", "LElbowRoll", "keyframes"), [[0, 20], [1, -5]], "field 'joints.LElbowRoll.keyframes[0]': [0, 20]"),
    (("joints", "RElbowRoll", "keyframes"), [[0, 5], [1, 185]], "field 'joints.RElbowRoll.keyframes[1]': [1, 185]"),
    ((*_J, "offset"), [5, -5], "field 'joints.LShoulderRoll.offset': [5, -5]"),
    ((*_J, "offset"), [-200, 0], "field 'joints.LShoulderRoll.offset': [-200, 0]"),
    ((*_J, "scale"), [-1, 1], "field 'joints.LShoulderRoll.scale': [-1, 1]"),
    ((*_J, "scale"), 1.2, "field 'joints.LShoulderRoll.scale': 1.2"),
    ((*_J, "sine"), {"amplitude": [-1, 2], "periods": 1}, "field 'joints.LShoulderRoll.sine.amplitude': [-1, 2]"),
    ((*_J, "sine"), {"amplitude": [1, 2], "periods": 0}, "field 'joints.LShoulderRoll.sine.periods': 0"),
    ((*_J, "sine"), {"amplitude": [1, 2], "periods": 1, "phase": [0, 3]},
     "field 'joints.LShoulderRoll.sine.phase': [0, 3]"),
    ((*_J, "sine"), {"amplitude": [1, 2], "periods": 1, "speed": 2}, "field 'joints.LShoulderRoll.sine.speed': 2"),
    ((*_J, "wobble"), 3, "field 'joints.LShoulderRoll.wobble': 3"),
    (("styles",), {"big": {"share": 2}}, "field 'styles.big.share': 2"),
    (("styles",), {"big": {"share": 0.1, "LShoulderRoll": {"offset": 500}}},
     "field 'styles.big.LShoulderRoll.offset': 500"),
    (("styles",), {"big": {"share": 0.1, "Head": {"offset": 5}}}, "field 'styles.big.Head'"),
    (("styles",), {"big": {"share": 0.1, "LShoulderRoll": {"shift": 5}}}, "field 'styles.big.LShoulderRoll.shift'"),
    (("tempo",), 2, "field 'tempo': 2 is an unknown field"),
]


@pytest.mark.parametrize(("path", "value", "named"), BAD, ids=[b[2].split(":")[0][7:] + f"={b[1]!r}" for b in BAD])
def test_every_bad_value_is_one_error_naming_file_field_and_value(path, value, named):
    with pytest.raises(SpecError) as info:
        parse_spec(_with(path, value), "my/bad.yaml")
    message = str(info.value)
    assert message.startswith("my/bad.yaml: ") and named in message
    assert "\n" not in message


def test_the_document_must_be_a_mapping(tmp_path):
    folder = _folder(tmp_path, "- just\n- a list\n")
    with pytest.raises(SpecError, match=r"0_x\.yaml: the document must be a mapping"):
        load_specs(folder)


def test_shipped_library_is_varied_and_described():
    specs = load_specs()
    assert len(specs) >= 13
    assert all(s.description for s in specs.values())
    overhead = [s.label for s in specs.values() if s.shoulder_stop > 90]
    lowered = [s.label for s in specs.values() if "lowered" in s.forearm.values()]
    assert len(overhead) >= 2 and len(lowered) >= 2
    # one-arm classes (one arm still: its shoulder keyframes span under 10 degrees at about hanging)
    one_arm = [s.label for s in specs.values()
               if any(max(abs(k[1]) for k in s.joints[j].keyframes) < 20 for j in ("LShoulderRoll", "RShoulderRoll"))]
    assert len(one_arm) >= 3


def test_template_and_contact_sheet(tmp_path):
    spec = parse_spec(ARMS_UP, "mine.yaml")
    a, b = template(spec), template(spec)
    np.testing.assert_array_equal(a.hinge_deg, b.hinge_deg)
    assert len(a.hinge_deg) == 30 and np.all(a.image_index == np.arange(30))  # mid length, no repeated frame
    sheet = contact_sheet([spec, load_specs()["wave"]], frames=4, scale=0.5)
    assert sheet.shape == (2 * (22 + 120), 4 * 160, 3)
    path = write_sheet(tmp_path / "sheet.png", sheet)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(SpecError, match="field 'frames'"):
        contact_sheet([spec], frames=1)
    with pytest.raises(SpecError, match="suffix"):
        write_sheet(tmp_path / "sheet.jpg", sheet)
