"""End to end: `pepper-imitate teach` on a small curriculum, a real SIGKILL in the middle and --resume, export.

Everything is real: the synthetic demonstrator renders and extracts every demonstration, the learner
trains, the samples are replayed in MuJoCo through the safety layer and the videos are encoded.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from evaluation.generalization import CENTRE_SHARE
from experiments.cli import main
from experiments.run.outputs import failed_classes
from experiments.run.session import REHEARSAL_BUDGET, SLACK
from pepper_sim.robot.joints import ARM_JOINTS, HAND_JOINTS, limit_arrays

REPO = Path(__file__).resolve().parents[2]
# Small but complete: two classes, up to 3 demonstrations each, every output on.
ARGS = ["--classes", "wave,fly", "--max-demos", "3", "--samples", "16", "-k", "2", "--seed", "7",
        "--judge-demos", "4,2", "--video-size", "96x72", "--quiet"]
CLASSES = ("wave", "fly")
WALL_CLOCK = "timing"  # the only report section allowed to differ between a resumed and an uninterrupted run


def _report(run: Path) -> dict:
    return json.loads((run / "report.json").read_text())


def _killed_then_resumed(run: Path) -> int:
    """Start `teach` in a subprocess, SIGKILL it right after its first checkpoint, resume in-process.

    Returns the step the killed process had checkpointed.
    """
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen([sys.executable, "-m", "experiments.cli", "teach", *ARGS, "--out", str(run)],
                            cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    pointer = run / "checkpoint" / "latest.json"
    deadline = time.monotonic() + 300
    while not pointer.exists():
        if proc.poll() is not None:
            pytest.fail(f"teach exited ({proc.returncode}) before its first checkpoint: {proc.stderr.read()[-2000:]}")
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail("no checkpoint within 300 s")
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL
    assert not (run / "report.json").exists()
    step = json.loads(pointer.read_text())["step"]
    assert main(["teach", "--resume", str(run), "--quiet"]) == 0
    return step


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("teach")
    full = root / "full"
    assert main(["teach", *ARGS, "--out", str(full)]) == 0
    resumed = root / "resumed"
    killed_at = _killed_then_resumed(resumed)
    return {"full": full, "resumed": resumed, "killed_at": killed_at}


def test_report_follows_the_stop_rule(runs) -> None:
    report = _report(runs["full"])
    cfg, curve, summary = report["config"], report["curve"], report["summary"]
    assert cfg["classes"] == list(CLASSES) and cfg["max_demos"] == 3
    assert cfg["stop_rule"] == "generalize" and report["judge"]["noise_floor"] is not None  # the teaching defaults
    assert [row["step"] for row in curve] == list(range(1, len(curve) + 1))
    assert summary["demos_total"] == len(curve) == sum(s["demos"] for s in summary["classes"].values())
    assert list(summary["classes"]) == list(CLASSES)
    for label in CLASSES:
        rows = [row for row in curve if row["class"] == label]
        assert [row["demos_seen"] for row in rows] == list(range(1, len(rows) + 1))
        streak, stopped, best = 0, None, 0.0
        for i, row in enumerate(rows):
            medium, diverse = row["robustness"][label]["medium"], row["diversity"][label] >= cfg["min_diversity"]
            centred = cfg["stop_rule"] == "paper" or row["heldout_balance"][label]["share"] >= CENTRE_SHARE
            streak = streak + 1 if medium >= cfg["target"] else 0
            best = max(best, medium) if diverse else best  # a best of collapsed samples sets no bar
            done = streak >= cfg["consecutive"] and diverse and centred and medium >= best - SLACK
            if done or i + 1 == cfg["max_demos"]:
                stopped = i + 1
                break
        assert stopped == len(rows), f"{label}: the loop went on after its stop rule fired (or stopped early)"
        assert [row["class_done"] for row in rows] == [False] * (len(rows) - 1) + [True]
        s = summary["classes"][label]
        assert s["reached_target"] == (streak >= cfg["consecutive"] and diverse and centred)
        assert all(("missing" in row) for row in rows) and (rows[-1]["missing"] == []) == s["reached_target"]
        assert s["robustness"] == curve[-1]["robustness"][label]
    # Every learned class is judged after every demonstration, with every metric.
    for row in curve:
        learned = list(dict.fromkeys(r["class"] for r in curve[: row["step"]]))
        for key in ("robustness", "executed_robustness", "executed_reachable", "diversity", "class_success",
                    "test_loss", "safety_rate", "failures", "hint"):
            assert list(row[key]) == learned, key
        for label in learned:
            assert 0.0 <= row["safety_rate"][label] <= 1.0
            assert row["safety"][label]["actions"] == cfg["n_executed"]
            assert row["hint"][label].startswith(f"{label}: ")
    # A finished class that fell more than SLACK below its best was rehearsed, and only then.
    finished: dict[str, float] = {}  # finished class -> best medium so far
    for row in curve:
        for label, best in finished.items():
            rehearsed = row["rehearsed"].get(label)
            before = row["robustness"][label]["medium"] if rehearsed is None else rehearsed["medium_before"]
            assert (before < best - SLACK) == (rehearsed is not None), (row["step"], label)
            if rehearsed is not None:
                assert 1 <= rehearsed["updates"] <= REHEARSAL_BUDGET
            if row["diversity"][label] >= cfg["min_diversity"]:  # (the row's diversity is that after rehearsal)
                finished[label] = max(best, before, row["robustness"][label]["medium"])
        assert set(row["rehearsed"]) <= set(finished)
        label = row["class"]
        if row["class_done"]:
            finished[label] = max((r["robustness"][label]["medium"] for r in curve[: row["step"]]
                                   if r["class"] == label and r["diversity"][label] >= cfg["min_diversity"]),
                                  default=float("-inf"))
    table = summary["table"]
    assert all(f"| {label} |" in table for label in CLASSES)
    assert table in (runs["full"] / "summary.md").read_text()
    for plot in report["plots"].values():
        assert (runs["full"] / plot).stat().st_size > 1000


def test_every_command_that_reached_the_motors_was_inside_the_limits(runs) -> None:
    motors = _report(runs["full"])["motor_commands"]
    limits = limit_arrays()
    assert motors["joints"] == list(ARM_JOINTS)
    assert motors["frames"] > 0
    assert np.all(np.asarray(motors["low"]) >= limits["lower"])
    assert np.all(np.asarray(motors["high"]) <= limits["upper"])


def test_videos_decode_with_the_expected_frames(runs) -> None:
    report = _report(runs["full"])
    assert list(report["videos"]) == list(CLASSES)
    for label, video in report["videos"].items():
        frames = list(iio.imiter(runs["full"] / video["path"], plugin="FFMPEG"))
        lengths = (video["demo_frames"], video["reconstruction_frames"], video["sample_frames"])
        assert video["frames"] == max(lengths) == len(frames)
        # in step: the reconstruction lasts as long as the demonstration (the lead-in is left out)
        assert video["demo_frames"] >= 27 and abs(video["reconstruction_frames"] - video["demo_frames"]) <= 1
        assert video["panels"] == ["demonstration (mirrored)", "robot: its reconstruction", "robot: a new sample"]
        assert frames[0].shape == (72, 3 * 96, 3)
        # Both robot panels move: their first and last frames differ.
        for panel in (slice(96, 192), slice(192, 288)):
            assert np.abs(frames[0][:, panel].astype(int) - frames[-1][:, panel].astype(int)).mean() > 0.1, label


def test_a_finished_run_folder_is_not_started_again(runs, capsys) -> None:
    before = (runs["full"] / "report.json").read_bytes()
    assert main(["teach", *ARGS, "--out", str(runs["full"])]) == 2
    assert "--resume" in capsys.readouterr().err
    assert (runs["full"] / "report.json").read_bytes() == before


def test_resumed_run_equals_the_uninterrupted_one(runs) -> None:
    full, resumed = _report(runs["full"]), _report(runs["resumed"])
    assert 1 <= runs["killed_at"] < full["summary"]["demos_total"]
    assert resumed[WALL_CLOCK]["resumed_at_step"] >= runs["killed_at"]
    assert full[WALL_CLOCK]["resumed_at_step"] is None
    del full[WALL_CLOCK], resumed[WALL_CLOCK]
    assert resumed == full


def test_a_run_that_renders_every_demonstration_writes_the_same_report(runs, tmp_path, monkeypatch) -> None:
    # the runs above read their demonstrations from the cache once the first one filled it
    monkeypatch.setenv("PEPPER_IMITATION_CACHE", "off")
    cold = tmp_path / "cold"
    assert main(["teach", *ARGS, "--out", str(cold)]) == 0
    a, b = _report(runs["full"]), _report(cold)
    assert {k: v for k, v in a.items() if k != WALL_CLOCK} == {k: v for k, v in b.items() if k != WALL_CLOCK}


def test_export_writes_angle_interpolation_args_within_limits(runs, tmp_path) -> None:
    out = tmp_path / "wave.json"
    assert main(["export", str(runs["full"]), "--label", "wave", "-n", "2", "--seed", "1", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    # the synthetic run learned the hands too (flag channels): the file drives them, NAOqi's open fraction
    assert doc["names"] == [*ARM_JOINTS, *HAND_JOINTS] and doc["isAbsolute"] is True
    q = np.asarray(doc["angleLists"])
    times = np.asarray(doc["timeLists"])
    assert q.shape == times.shape and q.shape[0] == 12 and q.shape[1] >= 2 * 27
    limits = limit_arrays((*ARM_JOINTS, *HAND_JOINTS))
    assert np.all(q >= limits["lower"][:, None]) and np.all(q <= limits["upper"][:, None])
    assert np.all(np.diff(times, axis=1) > 0)
    assert doc["lead_in_s"] > 0 and times[0, 0] == pytest.approx(doc["lead_in_s"])
    # No step beyond the velocity limit over one frame interval: the safety layer's limiter reached the file.
    assert np.all(np.abs(np.diff(q, axis=1)) <= limits["velocity"][:, None] * 0.1 + 1e-9)
    assert main(["export", str(runs["full"]), "--label", "dance", "--out", str(tmp_path / "d.json")]) == 2
    assert doc["retarget"] == "3d" and doc["safety"]["safe"]  # 3D: nothing clamped or shortened, nothing touched
    yaws = q[[ARM_JOINTS.index("LElbowYaw"), ARM_JOINTS.index("RElbowYaw")]]
    assert np.abs(yaws).max() > 0.05  # the 3D joints, ElbowYaw included, reach the file
    planar = tmp_path / "planar.json"
    assert main(["export", str(runs["full"]), "--label", "wave", "-n", "2", "--seed", "1", "--retarget", "planar",
                 "--out", str(planar)]) == 0
    flat = json.loads(planar.read_text())
    assert flat["retarget"] == "planar" and not np.asarray(flat["angleLists"])[
        [ARM_JOINTS.index("LElbowYaw"), ARM_JOINTS.index("RElbowYaw")]].any()


def test_sample_and_evaluate_take_a_teach_run_folder(runs, tmp_path, icdl_dir) -> None:
    from pepper_sim.files.motion_file import read_motions

    out = tmp_path / "wave.npz"
    assert main(["sample", str(runs["full"]), "--label", "wave", "-n", "5", "--out", str(out)]) == 0
    samples = read_motions(out)
    assert len(samples) == 5 and set(samples.labels) == {"wave"}
    report = tmp_path / "eval.json"
    assert main(["evaluate", str(runs["full"]), "--data", str(icdl_dir), "--samples", "4", "--out", str(report)]) == 0
    doc = json.loads(report.read_text())
    assert doc["classes"] == list(CLASSES) and set(doc["robustness"]) == set(CLASSES)


def test_real_demonstrations_with_their_own_judge_and_a_learner_config(icdl_dir, tmp_path, caplog) -> None:
    run = tmp_path / "real"
    learner_yaml = tmp_path / "learner.yaml"
    learner_yaml.write_text("model:\n  latent_dim: 8\ntrain:\n  repetitions: 3\n")
    args = ["teach", "--data", str(icdl_dir), "--classes", "dance", "--max-demos", "2", "--samples", "10", "-k", "1",
            "--config", str(learner_yaml), "--video-size", "64x48", "--out", str(run)]
    with caplog.at_level(logging.INFO):
        assert main(args) == 0
    # One progress line per demonstration (logged: output is not a terminal), with the numbers and a hint.
    lines = [r.getMessage() for r in caplog.records if r.getMessage().startswith("#")]
    assert len(lines) == 2 and all("robustness d/m/e" in line and "| dance: " in line for line in lines)
    report = _report(run)
    assert report["learner"]["model"]["latent_dim"] == 8 and report["learner"]["train"]["repetitions"] == 3
    judge = report["judge"]
    assert judge["source"].startswith(str(Path(icdl_dir).resolve()))
    assert judge["train"] == {"dance": 20} and judge["test"] == {"dance": 10}
    assert judge["noise_floor"]["LElbowRoll"] == {"mean": 0.29, "sd": 0.25}  # recorded judges have the floor too
    balance = report["summary"]["classes"]["dance"]["heldout_balance"]  # against the data's 10 test demonstrations
    assert 0.0 <= balance["share"] <= 0.5 and balance["feature"].endswith(" mean")
    assert len(report["curve"]) == 2 and report["summary"]["classes"]["dance"]["demos"] == 2
    assert not (run / "judge_demos.npz").exists()  # the data is read where it lies, never copied
    video = report["videos"]["dance"]
    frames = list(iio.imiter(run / video["path"], plugin="FFMPEG"))
    assert len(frames) == video["frames"] and frames[0].shape == (48, 3 * 64, 3)
    assert 27 <= video["demo_frames"] <= 33  # the first real dance demonstration, drawn as a stick figure


def test_the_report_page_loads_every_table_image_and_video_in_a_browser(runs, tmp_path) -> None:
    from tests.helpers.browser import check_report_page

    state = check_report_page(runs["full"] / "report.html", tmp_path / "report.png",
                              images=["plots/accuracy_matrix.png", "plots/learning_curves.png"],
                              videos=[f"videos/{c}.mp4" for c in CLASSES])
    assert state["tables"] == [1 + len(CLASSES)]  # header + one row per class
    # the page explains itself (check_report_page: a tooltip and a legend entry per column, no empty column, the
    # table inside its section); "real" is no word for the synthetic demonstrator's held-out demonstrations
    headers = [h["text"] for h in state["headers"][0]]
    assert "S20" not in headers and not any("real" in h for h in headers)  # 3 demos at most: S10-S20 are empty
    # hints only for the classes that ended below their target, each of those with a hint in the last row
    report = _report(runs["full"])
    failed = failed_classes(report)
    hinted = {label for label, hint in report["curve"][-1]["hint"].items() if hint and label in failed}
    assert {hint.split(":")[0] for hint in state["hints"]} == hinted
    assert set(failed) == {c for c, s in report["summary"]["classes"].items()
                           if not s["reached_target"] or s["robustness"]["medium"] < report["config"]["target"]}
    shot = iio.imread(tmp_path / "report.png")
    assert shot.shape[1] == 1200 and shot.shape[0] > 900 and shot.std() > 10


def _as_almotion_plays_it(doc: dict, lead_in_s: float, rate: float = 100.0) -> np.ndarray:
    """The file's motion at ``rate``: a cosine ease from home to the first key frame, then linear between frames."""
    from pepper_sim.robot.joints import home_vector

    q = np.asarray(doc["angleLists"]).T[:, : len(ARM_JOINTS)]  # the arms (the hands follow)
    times = np.asarray(doc["timeLists"][0]) - doc["timeLists"][0][0] + lead_in_s
    n = max(1, round(lead_in_s * rate))
    ease = (1.0 - np.cos(np.pi * np.arange(1, n + 1) / n)) / 2.0
    lead = home_vector() + ease[:, None] * (q[0] - home_vector())
    grid = np.arange(1, round((times[-1] - times[0]) * rate) + 1) / rate + times[0]
    rest = np.stack([np.interp(grid, times, q[:, j]) for j in range(q.shape[1])], axis=1)
    return np.vstack([lead, rest])


def test_a_too_short_export_lead_in_is_stretched_and_the_file_replays_within_the_limits(runs, tmp_path,
                                                                                         caplog) -> None:
    from pepper_sim.sim.simulator import PepperSimulator

    out = tmp_path / "fast.json"
    assert main(["export", str(runs["full"]), "--label", "wave", "--lead-in", "0.01", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    lead = doc["safety"]["lead_in"]
    assert lead["stretched"] and lead["requested_s"] == 0.01 and doc["lead_in_s"] == lead["shortest_s"] > 0.01
    assert doc["timeLists"][0][0] == pytest.approx(doc["lead_in_s"]) and lead["peak_velocity_ratio"] <= 1.0
    assert "stretched to" in caplog.text
    sim = PepperSimulator()
    as_written = sim.replay(_as_almotion_plays_it(doc, doc["lead_in_s"]), fps=100.0, lead_in=False)
    assert not any(as_written.safety.velocity_limited_frames.values()) and not any(
        as_written.safety.clamped_frames.values())
    assert as_written.safety.peak_velocity_ratio <= 1.0
    as_requested = sim.replay(_as_almotion_plays_it(doc, 0.01), fps=100.0, lead_in=False)
    assert any(as_requested.safety.velocity_limited_frames.values())  # what an unchecked file would ask
    default = tmp_path / "default.json"
    assert main(["export", str(runs["full"]), "--label", "wave", "--out", str(default)]) == 0
    gentle = json.loads(default.read_text())
    assert not gentle["safety"]["lead_in"]["stretched"] and gentle["safety"]["lead_in"]["peak_velocity_ratio"] < 0.5


@pytest.mark.parametrize("args", [["--lead-in", "1e15"], ["--lead-in", "1e308"], ["--lead-in", "nan"],
                                  ["--lead-in", "60.5"], ["-n", "100000"], ["-n", "0"]])
def test_export_refuses_what_would_not_be_safe_by_construction(runs, tmp_path, capsys, args) -> None:
    out = tmp_path / "x.json"
    assert main(["export", str(runs["full"]), "--label", "wave", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and ("field 'lead_in_s'" in err[0] or "field 'n'" in err[0]), err
    assert not out.exists()


def test_the_written_key_frames_are_checked_and_a_file_beyond_the_limits_refused(runs, tmp_path) -> None:
    from experiments.errors import ExperimentError
    from experiments.export_naoqi import check_key_frames

    out = tmp_path / "wave.json"
    assert main(["export", str(runs["full"]), "--label", "wave", "-n", "3", "--lead-in", "59.9", "--out",
                 str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["safety"]["key_frames"]["strictly_increasing"]
    assert 0 < doc["safety"]["key_frames"]["peak_velocity_ratio"] <= 1.001
    assert check_key_frames(doc) == doc["safety"]["key_frames"]
    same_time = {**doc, "timeLists": [[t[0]] * len(t) for t in doc["timeLists"]]}
    with pytest.raises(ExperimentError, match="field 'timeLists'"):
        check_key_frames(same_time)
    jump = np.asarray(doc["angleLists"])
    jump[:, 1::2] += 0.5  # 0.5 rad within 0.1 s: beyond every arm joint's velocity limit
    with pytest.raises(ExperimentError, match=r"field 'angleLists': .* times its velocity limit"):
        check_key_frames({**doc, "angleLists": jump.tolist()})
