"""`pepper-imitate import` and `stats` end to end, and every bad input: one error line, exit 2, no output file."""

from __future__ import annotations

import json
import os
import pickle
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from evaluation.intervals import Intervals
from experiments.cli import main
from pepper_sim.files.importers import load_icdl2022
from pepper_sim.files.motion_file import Motions, read_motions, write_motions


def _ok(t: int = 30) -> np.ndarray:
    a = np.zeros((t, 8))
    a[:, :4] = np.linspace(-60, 60, t)[:, None]
    a[::2, 4:] = 100.0
    return a


class _Payload:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[object, tuple[str]]:
        return os.system, (f"touch {self.marker}",)


def _icdl_tree(root: Path, name: str, data: bytes) -> Path:
    """A one-class ICDL tree: a good wave_0 and the folder ``name`` holding ``data`` as poses.pkl."""
    for folder, blob in (("wave_0", pickle.dumps(_ok())), (name, data)):
        (root / "traindata" / folder).mkdir(parents=True)
        (root / "traindata" / folder / "poses.pkl").write_bytes(blob)
    return root


def _frame(kp: object) -> dict:
    return {"version": 1.3, "people": [{"pose_keypoints_2d": kp}]}


ICDL_CASES: dict[str, tuple[str, Callable[[Path], bytes], str]] = {
    "os.system pickle": ("wave_1", lambda tmp: pickle.dumps(_Payload(tmp / "pwned")), "refused global 'posix.system'"),
    "truncated pickle": ("wave_1", lambda tmp: pickle.dumps(_ok())[:100], "truncated"),
    "shape (T, 3)": ("wave_1", lambda tmp: pickle.dumps(np.zeros((30, 3))), "shape must be (T, 8), got (30, 3)"),
    "NaN frames": ("wave_1", lambda tmp: pickle.dumps(np.where(np.arange(30)[:, None] == 4, np.nan, _ok())),
                   "field 'LShoulderRoll': non-finite value nan at frame 4"),
    "empty sequence": ("wave_1", lambda tmp: pickle.dumps(np.zeros((0, 8))), "empty sequence"),
    "T > 1000": ("wave_1", lambda tmp: pickle.dumps(_ok(1001)), "T=1001 exceeds"),
    "non-numeric": ("wave_1", lambda tmp: pickle.dumps(np.full((30, 8), "x")), "non-numeric content"),
    "folder without label": ("_1", lambda tmp: pickle.dumps(_ok()), "field 'folder name': '_1'"),
    "flag not 0/100": ("wave_1", lambda tmp: pickle.dumps(np.where(np.arange(8) == 6, 50.0, _ok())),
                       "field 'LHandOpen': value 50.0 at frame 0"),
    "angle beyond 180": ("wave_1", lambda tmp: pickle.dumps(np.where(np.arange(8) == 1, 200.0, _ok())),
                         "field 'LElbowRoll': value 200.0"),
}

OPENPOSE_CASES: dict[str, tuple[object, str]] = {
    "no people": ({"version": 1.3, "people": []}, "field 'people': no person detected"),
    "people missing": ({"version": 1.3}, "field 'people': missing"),
    "keypoints missing": ({"people": [{"face_keypoints_2d": []}]}, "field 'people[0].pose_keypoints_2d': missing"),
    "wrong keypoint count": (_frame([1.0] * 30), "30 numbers, expected 54 or 75"),
    "non-numeric keypoints": (_frame(["a"] * 54), "not a list of numbers"),
    "not JSON": ("{nope", "not valid JSON"),
}


def _run_failing(argv: list[str], out: Path, capsys: pytest.CaptureFixture[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert not out.exists() and not list(out.parent.glob(f".{out.name}*")), "partial output left behind"
    return err


@pytest.mark.parametrize("case", list(ICDL_CASES))
def test_bad_icdl_input_is_one_clear_error(case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    name, make, expected = ICDL_CASES[case]
    root = _icdl_tree(tmp_path / "icdl", name, make(tmp_path))
    out = tmp_path / "out" / "motions.npz"
    out.parent.mkdir()
    err = _run_failing(["import", str(root), "--format", "icdl2022", "--out", str(out)], out, capsys)
    assert expected in err and str(root / "traindata" / name) in err
    assert not (tmp_path / "pwned").exists()
    assert main(["stats", str(root)]) == 2  # stats reads the folder the same way


@pytest.mark.parametrize("case", list(OPENPOSE_CASES))
def test_bad_openpose_input_is_one_clear_error(case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    doc, expected = OPENPOSE_CASES[case]
    folder = tmp_path / "wave_0"
    folder.mkdir()
    (folder / "c_000000000000_keypoints.json").write_text(json.dumps(_frame([1.0] * 54)))
    bad = folder / "c_000000000001_keypoints.json"
    bad.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    out = tmp_path / "motions.npz"
    err = _run_failing(["import", str(folder), "--format", "openpose", "--out", str(out)], out, capsys)
    assert expected in err and str(bad) in err


def test_openpose_folder_name_without_label(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "clip"
    folder.mkdir()
    (folder / "c_0_keypoints.json").write_text(json.dumps(_frame([1.0] * 54)))
    out = tmp_path / "m.npz"
    assert "no label" in _run_failing(["import", str(folder), "--format", "openpose", "--out", str(out)], out, capsys)
    assert main(["import", str(folder), "--format", "openpose", "--label", "wave", "--out", str(out)]) == 0
    assert read_motions(out).labels.tolist() == ["wave"]
    assert main(["stats", str(out)]) == 0  # no split: intervals fitted on all sequences
    assert "wave     all" in capsys.readouterr().out


def test_import_and_stats_on_the_real_dataset(icdl_dir: Path, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "motions.npz"
    assert main(["import", str(icdl_dir), "--format", "icdl2022", "--out", str(out)]) == 0
    m = read_motions(out)
    assert len(m) == 90 and sorted(set(m.split.tolist())) == ["test", "train"]
    assert "90 sequences (train 60, test 30)" in capsys.readouterr().out
    fig, ivs = tmp_path / "fig3.png", tmp_path / "intervals.json"
    assert main(["stats", str(out), "--plot", str(fig), "--out", str(ivs)]) == 0
    printed = capsys.readouterr().out
    assert "judge fly" in printed and fig.read_bytes()[:4] == b"\x89PNG"
    # dance_6 and dance_10 of the training data are byte-identical files; nothing else is within 1 deg
    assert "dance[train] #6 = dance[train] #10 (identical)" in printed
    doc = json.loads(ivs.read_text())
    train = m.where(split="train")
    fitted = Intervals.fit(train.angles_deg, train.lengths, train.labels)
    assert np.array_equal(Intervals.from_dict(doc).low, fitted.low)
    rates = doc["stats"]["pass_rates"]
    assert all(rates[c]["train"]["difficult"] == 1.0 for c in rates)
    assert min(v for row in doc["stats"]["cross_class_rejection_medium"].values() for v in row.values()) >= 0.9
    # the ICDL folder directly gives the same intervals
    assert main(["stats", str(icdl_dir), "--out", str(tmp_path / "direct.json")]) == 0
    assert json.loads((tmp_path / "direct.json").read_text())["classes"] == doc["classes"]


def test_stats_reports_near_duplicates_in_any_motion_file(icdl_dir: Path, tmp_path: Path) -> None:
    m = load_icdl2022(icdl_dir).where(label="wave", split="train")
    first = m.sequence(0)
    near = first + np.random.default_rng(0).normal(0, 0.3, first.shape)  # 0.3 deg of noise: a near-duplicate
    sequences = [m.sequence(i) for i in range(1, len(m))] + [first, near]
    planted = Motions.from_sequences(sequences, ["wave"] * len(sequences), source="planted")
    path = tmp_path / "planted.npz"
    write_motions(path, planted)
    out = tmp_path / "stats.json"
    assert main(["stats", str(path), "--out", str(out)]) == 0
    pairs = json.loads(out.read_text())["stats"]["duplicates"]
    assert [(p["a"], p["b"], p["identical"]) for p in pairs] == [("wave[all] #19", "wave[all] #20", False)]
    assert 0.2 < pairs[0]["distance"] < 0.4


@pytest.mark.parametrize(("argv_tail", "expected"), [
    (["--out", "m.txt"], "suffix '.txt' is not '.npz'"),
    (["--label", "jump", "--out", "m.npz"], "label='jump'"),
])
def test_bad_import_options(icdl_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                            argv_tail: list[str], expected: str) -> None:
    argv = ["import", str(icdl_dir), "--format", "icdl2022", *[str(tmp_path / a) if a.endswith(("txt", "npz"))
                                                                else a for a in argv_tail]]
    assert expected in _run_failing(argv, tmp_path / argv_tail[-1], capsys)


def test_stats_refuses_a_bad_plot_suffix_before_writing(icdl_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "iv.json"
    assert main(["stats", str(icdl_dir), "--plot", str(tmp_path / "f.bmp"), "--out", str(out)]) == 2
    assert not out.exists()


def test_openpose_too_long_or_mixed_layouts(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    long = tmp_path / "wave_0"
    long.mkdir()
    for i in range(1001):
        (long / f"c_{i:012d}_keypoints.json").write_text(json.dumps(_frame([1.0] * 54)))
    out = tmp_path / "m.npz"
    assert "T=1001 exceeds" in _run_failing(["import", str(long), "--format", "openpose", "--out", str(out)],
                                            out, capsys)
    mixed = tmp_path / "wave_1"
    mixed.mkdir()
    (mixed / "a_keypoints.json").write_text(json.dumps(_frame([1.0] * 54)))
    (mixed / "b_keypoints.json").write_text(json.dumps(_frame([1.0] * 75)))
    assert "mix layouts" in _run_failing(["import", str(mixed), "--format", "openpose", "--out", str(out)],
                                         out, capsys)


def test_stats_scores_what_the_simulated_robot_really_did(icdl_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "iv.json"
    assert main(["stats", str(icdl_dir), "--executed", "--out", str(out)]) == 0
    stats = json.loads(out.read_text())["stats"]
    executed = stats["executed_pass_rates"]
    assert set(executed) == {"dance", "fly", "wave"} and set(executed["fly"]) == {"train", "test"}
    # 3D retargeting shows the people's pictures, elbows folded to 180 deg included: the measured motion of the
    # training demos stays inside their intervals
    assert all(executed[c]["train"]["medium"] >= 0.9 for c in executed)
    planar = tmp_path / "planar.json"
    assert main(["stats", str(icdl_dir), "--executed", "--retarget", "planar", "--out", str(planar)]) == 0
    stats = json.loads(planar.read_text())["stats"]
    executed = stats["executed_pass_rates"]
    # planar: fly stays inside the frontal-plane reach and survives execution; dance bends the right elbow to
    # about 100 degrees, beyond the 89.5 of an elbow in the frontal plane, so the measured motion leaves them.
    assert executed["fly"]["train"]["medium"] >= 0.8
    assert executed["dance"]["train"]["easy"] < 0.5 < stats["pass_rates"]["dance"]["train"]["easy"]
    assert "right elbow mean too low" in stats["executed_hints_medium"]["dance"]
