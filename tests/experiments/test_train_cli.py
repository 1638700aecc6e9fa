"""`pepper-imitate train | sample | evaluate` end to end on a small cut of the real dataset."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from evaluation.forgetting import validate_rows
from experiments.cli import main
from pepper_sim.files.importers import load_icdl2022
from pepper_sim.files.motion_file import Motions, read_motions, write_motions

SMALL_YAML = """\
model: {d_model: 16, ff_size: 32, heads: 2, latent_dim: 4}
train: {lr: 2e-3, repetitions: 2}
replay: {replay_ratio: 1.0}
"""


@pytest.fixture(scope="module")
def small_data(icdl_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """3 train + 2 test demos of wave and fly, as a motion file with a split."""
    motions = load_icdl2022(icdl_dir)
    keep = []
    for label in ("wave", "fly"):
        for split, n in (("train", 3), ("test", 2)):
            keep += list(np.flatnonzero((motions.labels == label) & (motions.split == split))[:n])
    path = tmp_path_factory.mktemp("data") / "small.npz"
    write_motions(path, motions.select(keep))
    return path


@pytest.fixture(scope="module")
def config(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cfg") / "small.yaml"
    path.write_text(SMALL_YAML)
    return path


@pytest.fixture(scope="module")
def trained(small_data: Path, config: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    run = tmp_path_factory.mktemp("run") / "run"
    rc = main(["train", str(small_data), "--strategy", "replay-continuous", "--classes", "wave,fly",
               "--config", str(config), "--seed", "3", "--samples", "12", "--out", str(run)])
    assert rc == 0
    return run


def test_train_writes_report_checkpoint_and_plots(trained: Path) -> None:
    report = json.loads((trained / "report.json").read_text())
    curve = report["curve"]
    validate_rows(curve)
    assert [(r["class"], r["demos_seen"], r["step"]) for r in curve] == [
        ("wave", 1, 1), ("wave", 2, 2), ("wave", 3, 3), ("fly", 1, 4), ("fly", 2, 5), ("fly", 3, 6)]
    assert set(curve[0]["robustness"]) == {"wave"} and set(curve[-1]["robustness"]) == {"wave", "fly"}
    for key in ("diversity", "class_success", "test_loss"):
        assert set(curve[-1][key]) == {"wave", "fly"}
    assert report["learner"]["model"]["d_model"] == 16 and report["learner"]["train"]["repetitions"] == 2
    assert report["config"]["protocol"] == "train" and report["config"]["learner"]["model"]["d_model"] == 16
    assert set(report["summary"]["forgetting"]) == {"wave", "fly"}
    assert len(report["accuracy_matrix"]["robustness"]) == 2
    assert report["summary"]["classes"]["wave"]["demos"] == 3 and report["summary"]["all_reached"] is None
    for name in ("plots/learning_curves.png", "plots/accuracy_matrix.png", "summary.md", "run_config.json",
                 "checkpoint/latest.json"):
        assert (trained / name).stat().st_size > 0


def test_the_report_page_shows_the_table_and_the_plots(trained: Path, tmp_path: Path) -> None:
    from tests.helpers.browser import check_report_page

    state = check_report_page(trained / "report.html", tmp_path / "page.png",
                              images=["plots/learning_curves.png", "plots/accuracy_matrix.png"])
    assert state["tables"] == [1 + 2]  # header, wave, fly


def test_export_takes_a_train_run_folder(trained: Path, tmp_path: Path) -> None:
    out = tmp_path / "wave.json"
    assert main(["export", str(trained), "--label", "wave", "--seed", "2", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["checkpoint"] == "checkpoint/step_0006/learner" and doc["retarget"] == "3d" and doc["fps"] == 10.0
    q = np.asarray(doc["angleLists"])
    assert q.shape[0] == 10 and q.shape[1] >= 2 and np.isfinite(q).all()
    assert not doc["safety"]["lead_in"]["stretched"]
    assert main(["export", str(tmp_path), "--label", "wave", "--out", str(tmp_path / "x.json")]) == 2


def test_same_seed_reproduces_the_report(trained: Path, small_data: Path, tmp_path: Path,
                                        caplog: pytest.LogCaptureFixture) -> None:
    """The same settings, half of them given as SECTION.FIELD=VALUE overrides, give the same report; the run logs
    a line per demonstration and the progress, as teach does."""
    partial = tmp_path / "partial.yaml"
    partial.write_text("model: {d_model: 16, ff_size: 32}\nreplay: {replay_ratio: 1.0}\n")
    again = tmp_path / "again"
    assert main(["train", str(small_data), "model.heads=2", "--strategy", "replay-continuous", "--classes",
                 "wave,fly", "--config", str(partial), "--seed", "3", "--samples", "12", "--no-plots", "--out",
                 str(again), "model.latent_dim=4", "train.lr=2e-3", "train.repetitions=2"]) == 0
    a = json.loads((trained / "report.json").read_text())
    b = json.loads((again / "report.json").read_text())
    assert a["curve"] == b["curve"] and a["learner"] == b["learner"]
    assert b["config"]["learner"]["train"] == {"lr": 0.002, "repetitions": 2}
    demos = [m for m in caplog.messages if " demo " in m and "robustness d/m/e" in m]
    assert len(demos) == 6 and "(target" not in demos[0]  # train has no target
    assert any(m.startswith("progress: 6/6 demonstrations") and m.endswith("about 0 s left") for m in caplog.messages)


def test_sample_writes_a_motion_file_in_degrees(trained: Path, tmp_path: Path) -> None:
    out = tmp_path / "s.npz"
    assert main(["sample", str(trained), "--label", "fly", "-n", "7", "--seed", "1", "--out", str(out)]) == 0
    m = read_motions(out)
    assert len(m) == 7 and set(m.labels.tolist()) == {"fly"}
    assert np.abs(m.angles_deg).max() > 1.0  # degrees, not normalised units
    # --temperature scales the spread: 0 draws the class template (identical samples for equal lengths)
    cold = tmp_path / "cold.npz"
    assert main(["sample", str(trained), "--label", "fly", "-n", "7", "--temperature", "0",
                 "--out", str(cold)]) == 0
    c = read_motions(cold)
    same = c.lengths == c.lengths[0]
    assert np.abs(c.angles_deg[same] - c.angles_deg[same][0]).max() < 1e-4
    assert not np.array_equal(m.angles_deg, c.angles_deg)


def test_evaluate_scores_the_run(trained: Path, small_data: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "eval.json"
    assert main(["evaluate", str(trained), "--data", str(small_data), "--samples", "12", "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    table = capsys.readouterr().out.splitlines()
    assert table[0].startswith("| class | robustness d / m / e |") and table[2].startswith("| wave | ")
    assert f"{result['robustness']['fly']['medium']:.2f} / " in table[3]
    assert result["classes"] == ["wave", "fly"]
    for label in ("wave", "fly"):
        assert 0.0 <= result["robustness"][label]["medium"] <= 1.0


def _no_split(small_data: Path, tmp_path: Path) -> Path:
    m = read_motions(small_data)
    path = tmp_path / "nosplit.npz"
    write_motions(path, Motions(m.angles_deg, m.lengths, m.labels))
    return path


def test_bad_input_exits_2_with_one_clear_line(small_data: Path, config: Path, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    bad_cfg = tmp_path / "bad.yaml"
    bad_cfg.write_text("train: {lr: -0.1}\n")
    typo_cfg = tmp_path / "typo.yaml"
    typo_cfg.write_text("model: {d_modle: 8}\n")
    cases = [
        (["train", str(small_data), "--strategy", "naive", "--config", str(bad_cfg), "--out", str(tmp_path / "a")],
         r"bad\.yaml.*TrainConfig\.lr.*-0\.1"),
        (["train", str(small_data), "--strategy", "naive", "--config", str(typo_cfg), "--out", str(tmp_path / "b")],
         r"typo\.yaml.*d_modle"),
        (["train", str(small_data), "--strategy", "naive", "--classes", "wave,salsa", "--out", str(tmp_path / "c")],
         "salsa"),
        (["train", str(_no_split(small_data, tmp_path)), "--strategy", "naive", "--out", str(tmp_path / "d")],
         "split"),
        (["sample", str(tmp_path / "missing"), "--label", "wave", "--out", str(tmp_path / "s.npz")], "not found"),
        (["sample", str(tmp_path), "--label", "wave", "--temperature", "-1", "--out", str(tmp_path / "s.npz")],
         r"--temperature.*-1"),
    ]
    for argv, pattern in cases:
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1
        assert re.search(pattern, err), err
    assert not (tmp_path / "a").exists() and not (tmp_path / "s.npz").exists()


def test_batches_of_several_demos_are_presented_together(small_data: Path, tmp_path: Path) -> None:
    from tests.helpers.train_runs import train_report

    report = train_report(small_data, "naive", tmp_path / "run", classes=["fly", "wave"], seed=0, n_samples=4,
                          learner={"model": {"d_model": 16, "ff_size": 32, "heads": 2},
                                   "train": {"batch_size": 2, "repetitions": 1}})
    assert [(r["class"], r["demos_seen"], r["step"]) for r in report["curve"]] == [
        ("fly", 2, 2), ("fly", 3, 3), ("wave", 2, 5), ("wave", 3, 6)]
    # fewer than 5 demos: no milestone
    assert {c: s["medium_at"] for c, s in report["summary"]["classes"].items()} == {"fly": {}, "wave": {}}


def test_an_interrupted_train_run_resumes_to_the_same_report(small_data: Path, config: Path, tmp_path: Path,
                                                             trained: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from experiments.run import session

    run, steps = tmp_path / "cut", []
    original = session.Session._step

    def step(self, label: str) -> dict:
        if len(steps) == 4:  # interrupted after the 4th demonstration's checkpoint
            raise KeyboardInterrupt
        steps.append(label)
        return original(self, label)

    monkeypatch.setattr(session.Session, "_step", step)
    assert main(["train", str(small_data), "--strategy", "replay-continuous", "--classes", "wave,fly",
                 "--config", str(config), "--seed", "3", "--samples", "12", "--out", str(run)]) == 130
    monkeypatch.setattr(session.Session, "_step", original)
    # checkpoints when a class ends (the train default): the latest is wave's last step, fly's first is redone
    assert not (run / "report.json").exists() and [p.name for p in (run / "checkpoint").glob("step_*")] == ["step_0003"]
    assert main(["train", "--resume", str(run)]) == 0
    a = json.loads((trained / "report.json").read_text())
    b = json.loads((run / "report.json").read_text())
    assert a["curve"] == b["curve"] and a["summary"] == b["summary"] and b["timing"]["resumed_at_step"] == 3
