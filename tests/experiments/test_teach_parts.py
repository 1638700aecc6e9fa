"""The teaching loop's parts on their own: settings, state and checkpoint pointer, video composition."""

from __future__ import annotations

import json

import numpy as np
import pytest

from experiments.cli import main
from experiments.errors import ExperimentError
from experiments.run.config import RunConfig, derive_seed
from experiments.run.state import MotorRange, latest_step_dir, load_state
from experiments.run.video import side_by_side, stick_figure_clip
from pepper_sim.files.motion_file import Motions, write_motions
from tests.helpers.run_state import run_state


@pytest.mark.parametrize(("field", "value", "needle"), [
    ("classes", (), "classes"),
    ("classes", ("wave", "wave"), "distinct"),
    ("strategy", "greedy", "strategy"),
    ("target", 1.5, "target"),
    ("target", 0.0, "target"),
    ("max_demos", 0, "max_demos"),
    ("n_samples", 1, "n_samples"),
    ("n_executed", -1, "n_executed"),
    ("protocol", "lecture", "protocol"),
    ("demos", 0, "demos"),
    ("consecutive", True, "consecutive"),
    ("stop_rule", "lucky", "stop_rule"),
    ("balance_centre", "mode", "balance_centre"),
    ("noise_floor", True, "noise_floor"),
])
def test_config_rejects_bad_values_naming_the_field(field: str, value: object, needle: str) -> None:
    with pytest.raises(ExperimentError, match=needle):
        RunConfig(**{field: value})


def test_config_cross_field_rules_and_round_trip() -> None:
    with pytest.raises(ExperimentError, match="n_executed"):
        RunConfig(n_samples=5, n_executed=6)
    with pytest.raises(ExperimentError, match="consecutive"):
        RunConfig(max_demos=1, consecutive=2)
    cfg = RunConfig(classes=["fly", "wave"], seed=3, data="x.npz")
    assert cfg.classes == ("fly", "wave")
    again = RunConfig.from_dict(json.loads(json.dumps(cfg.to_dict())))
    assert again == cfg
    with pytest.raises(ExperimentError, match=r"run\.json: unknown field RunConfig\.speed"):
        RunConfig.from_dict({**cfg.to_dict(), "speed": 2}, "run.json")


def test_cli_bad_settings_exit_2(tmp_path, capsys) -> None:
    assert main(["teach", "--target", "2", "--out", str(tmp_path / "r"), "--quiet"]) == 2
    assert "target" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
    assert main(["teach", "--resume", str(tmp_path / "none")]) == 2
    assert "run_config.json" in capsys.readouterr().err
    assert main(["teach", "--resume", str(tmp_path), "--seed", "3"]) == 2
    assert "drop option 'seed'" in capsys.readouterr().err


def test_bad_demonstration_sources_exit_2_before_claiming_the_run_folder(tmp_path, capsys) -> None:
    seqs = [np.full((30, 4), v, np.float32) for v in (10.0, 20.0, 30.0)]
    no_split = tmp_path / "no_split.npz"
    write_motions(no_split, Motions.from_sequences(seqs, ["wave"] * 3))
    one_test = tmp_path / "one_class.npz"
    write_motions(one_test, Motions.from_sequences(seqs, ["wave"] * 3, split=["train", "train", "test"]))
    cases = [(["--data", str(no_split), "--classes", "wave"], "field 'split'"),
             (["--data", str(one_test), "--classes", "wave,fly"], "no class 'fly'"),
             (["--data", str(tmp_path / "missing.npz"), "--classes", "wave"], "not found"),
             (["--classes", "wave,moonwalk"], "no class 'moonwalk'")]
    for i, (args, needle) in enumerate(cases):
        run = tmp_path / f"run{i}"
        assert main(["teach", *args, "--quiet", "--out", str(run)]) == 2
        assert needle in capsys.readouterr().err
        assert not run.exists()


def test_seeds_differ_per_stream_and_are_stable() -> None:
    seeds = {derive_seed(0, 1, c, i) for c in range(3) for i in range(20)}
    assert len(seeds) == 60
    assert derive_seed(0, 1, 2, 3) == derive_seed(0, 1, 2, 3)
    assert derive_seed(0, 1, 2, 3) != derive_seed(1, 1, 2, 3)


def test_motor_range_folds_extremes() -> None:
    m = MotorRange()
    m.add(np.array([[0.0, 1.0], [2.0, -1.0]]))
    m.add(np.array([[-3.0, 0.5]]))
    assert (m.low, m.high, m.frames) == ([-3.0, -1.0], [2.0, 1.0], 3)


def test_state_checkpoint_pointer_errors(tmp_path) -> None:
    with pytest.raises(ExperimentError, match="no checkpoint"):
        latest_step_dir(tmp_path)
    (tmp_path / "checkpoint").mkdir()
    (tmp_path / "checkpoint" / "latest.json").write_text("{not json")
    with pytest.raises(ExperimentError, match="not valid JSON"):
        latest_step_dir(tmp_path)
    (tmp_path / "checkpoint" / "latest.json").write_text('{"step": 1, "dir": "../../elsewhere"}')
    with pytest.raises(ExperimentError, match=r"Pointer\.dir: '\.\./\.\./elsewhere' is invalid"):
        latest_step_dir(tmp_path)
    (tmp_path / "checkpoint" / "latest.json").write_text('{"step": 1, "dir": "step_0001"}')
    with pytest.raises(ExperimentError, match="step_0001"):
        latest_step_dir(tmp_path)
    step = tmp_path / "checkpoint" / "step_0001"
    step.mkdir()
    state = run_state(1)
    (step / "run_state.json").write_text(json.dumps(state.to_dict()))
    with pytest.raises(ExperimentError, match="incomplete learner checkpoint"):
        latest_step_dir(tmp_path)
    (step / "learner").mkdir()
    (step / "learner" / "manifest.json").write_text("{}")
    assert load_state(latest_step_dir(tmp_path)) == state
    (step / "run_state.json").write_text(json.dumps({**state.to_dict(), "extra": 1}))
    with pytest.raises(ExperimentError, match=r"RunState\.extra"):
        load_state(step)


def test_side_by_side_holds_the_shorter_clip() -> None:
    left = [np.full((240, 320, 3), 10 * i, np.uint8) for i in range(5)]
    right = [np.full((480, 640, 3), 200, np.uint8) for _ in range(8)]
    frames = side_by_side([left, right], 160, 120, ["demonstrator", "robot"])
    assert len(frames) == 8
    assert all(f.shape == (120, 320, 3) and f.dtype == np.uint8 for f in frames)
    # Past its end the left clip shows its last frame (value 40), away from the caption.
    assert frames[7][100, 80].tolist() == [40, 40, 40]
    assert frames[7][100, 240].tolist() == [200, 200, 200]
    with pytest.raises(ValueError, match="every clip needs frames"):
        side_by_side([[], right], 160, 120, ["a", "b"])
    three = side_by_side([left, right, left], 160, 120, ["a", "b", "c"])
    assert three[0].shape == (120, 480, 3) and three[7][100, 400].tolist() == [40, 40, 40]


def test_stick_figure_follows_the_angles() -> None:
    # Left column pair: upper arm straight out (90 deg), forearm straight (0): the wrist is level with the shoulder.
    planar = np.array([[90.0, 0.0, -10.0, 5.0], [5.0, -5.0, -80.0, 120.0]])
    frames = stick_figure_clip(planar, np.array([[False, False], [False, True]]))
    assert len(frames) == 2 and frames[0].shape == (240, 320, 3)
    red = np.all(frames[0] == (200, 60, 40), axis=2)
    ys, xs = np.nonzero(red[:, :160])
    assert xs.min() < 30 and abs(ys[xs.argmin()] - 122) <= 3  # far left, at shoulder height
    red = np.all(frames[1] == (200, 60, 40), axis=2)
    ys, _ = np.nonzero(red[:, 160:])
    assert ys.min() < 110  # the right-hand arm, flagged up, reaches above the shoulders


def test_sample_counts_and_model_sizes_beyond_the_budget_are_refused_before_the_folder_is_claimed(tmp_path,
                                                                                                   capsys) -> None:
    with pytest.raises(ExperimentError, match=r"RunConfig\.n_samples: 1000000 is invalid"):
        RunConfig(n_samples=1_000_000)
    with pytest.raises(ExperimentError, match=r"RunConfig\.learner: .*RunConfig\.n_samples: 10,000 sequences"):
        RunConfig(n_samples=10_000, n_executed=0)
    config = tmp_path / "huge.yaml"
    config.write_text("model: {d_model: 2048, layers: 32, ff_size: 8192}\n")
    run = tmp_path / "run"
    assert main(["teach", "--config", str(config), "--out", str(run), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "huge.yaml: section 'model'" in err[0] and "memory budget" in err[0], err
    assert not run.exists()


def test_torch_running_out_of_memory_is_one_line() -> None:
    import torch

    from experiments.cli import error_line, out_of_memory

    with pytest.raises(RuntimeError) as info:
        torch.empty(2**50)  # 4 PiB: the allocator refuses at once
    assert out_of_memory(info.value)
    line = error_line(info.value)
    assert line.startswith("out of memory in torch (") and "\n" not in line
    assert not out_of_memory(RuntimeError("shape mismatch"))


def test_the_judge_yardsticks_take_at_most_a_bounded_spread_of_each_class() -> None:
    from experiments.run.judge import spread_rows

    labels = ["wave"] * 250 + ["fly"] * 5
    motions = Motions.from_sequences([np.full((3, 4), i, np.float32) for i in range(255)], labels)
    kept = spread_rows(motions, 100)
    assert kept.labels.tolist().count("wave") == 100 and kept.labels.tolist().count("fly") == 5
    first = kept.angles_deg[:, 0, 0].tolist()
    assert first[0] == 0 and 249 in first and first == sorted(first)  # evenly spread, ends included, file order
    assert np.array_equal(spread_rows(motions, 1000).angles_deg, motions.angles_deg)


def test_a_judge_file_of_other_settings_is_refused(tmp_path) -> None:
    from experiments.run.sources import JUDGE_FILE, SyntheticDemos

    rng = np.random.default_rng(0)
    other = Motions.from_sequences([rng.normal(size=(30, 4)).astype(np.float32) for _ in range(3)], ["wave"] * 3,
                                   split=["train", "train", "test"])
    write_motions(tmp_path / JUDGE_FILE, other)
    source = SyntheticDemos(0, ("wave",), reference_demos=20, heldout_demos=10, run_dir=tmp_path)
    with pytest.raises(ExperimentError, match=r"judge_demos\.npz: field 'labels': \['wave'\] with \[2, 1\] train"):
        source.judge_motions()


def test_stick_figure_draws_frontal_arms_over_the_head_and_the_hands() -> None:
    up = np.array([[175.0, -5.0, -175.0, 5.0]])
    frames = stick_figure_clip(up, None, "frontal", np.array([[True, False]]))
    red = np.all(frames[0] == (200, 60, 40), axis=2)
    ys, _ = np.nonzero(red)
    assert ys.min() < 40  # both wrists far above the shoulders (y 122) and the head (y 72 to 112)
    left, right = red[:, :160], red[:, 160:]
    # the open hand is a filled disc, the closed one a ring: more red pixels on the open side near the top
    assert left[:50].sum() > right[:50].sum()


def test_the_judge_has_the_noise_floor_only_when_asked(icdl_dir) -> None:
    from evaluation.intervals import NOISE_FLOOR_DEG, Intervals
    from experiments.run.judge import Judge
    from experiments.run.sources import load_dataset

    motions = load_dataset(icdl_dir)
    train = motions.where(split="train")
    fitted = Intervals.fit(train.angles_deg, train.lengths, train.labels)
    paper = Judge.from_motions(motions, "icdl")  # what train runs and reproduce judge with: the paper's intervals
    assert np.array_equal(paper.intervals.low, fitted.low) and np.array_equal(paper.intervals.high, fitted.high)
    assert paper.describe()["noise_floor"] is None and paper.evaluator(10, 0).floor is None
    floored = Judge.from_motions(motions, "icdl", noise_floor=True)
    expected = fitted.with_floor(NOISE_FLOOR_DEG)
    assert np.array_equal(floored.intervals.low, expected.low) and np.array_equal(floored.intervals.high,
                                                                                   expected.high)
    assert (floored.reachable.high - floored.reachable.low >= NOISE_FLOOR_DEG - 1e-9).all()
    assert floored.describe()["noise_floor"]["LElbowRoll"] == {"mean": 0.29, "sd": 0.25}
    assert floored.evaluator(10, 0).floor is NOISE_FLOOR_DEG


def test_the_evaluator_counts_the_balance_around_the_runs_centres() -> None:
    from evaluation.generalization import heldout_balance
    from experiments.run.judge import Judge

    rng = np.random.default_rng(0)
    t = np.arange(30)[:, None]
    angles = [np.array([40.0, -60.0, -40.0, 60.0]) + 5 * np.sin(t / 4 + rng.uniform(0, 6)) + rng.normal(0, 3, 4)
              for _ in range(30)]
    angles[-1] = angles[-1] + [0.0, 0.0, 40.0, 0.0]  # one held-out take far off: the mean leaves the median's band
    motions = Motions.from_sequences(angles, ["mine"] * 30, fps=10.0, arm_up=[np.zeros((30, 2), bool)] * 30,
                                     split=["train"] * 20 + ["test"] * 10)
    judge = Judge.from_motions(motions, "synthetic")
    heldout = np.stack(angles[20:])
    samples = np.repeat(heldout.mean(axis=0, keepdims=True), 5, axis=0)  # the held-out mean pose, held
    lengths = np.full(5, 30)
    shares = {}
    for centres in (("median",), ("median", "mean")):
        row = judge.evaluator(10, 0, centres=centres)(None, samples={"mine": (samples, lengths, None)}, heldout=[])
        assert row["heldout_balance"]["mine"] == heldout_balance(samples, lengths, heldout, np.full(10, 30),
                                                                 centres=centres)
        shares[centres] = row["heldout_balance"]["mine"]["share"]
    assert shares[("median",)] < shares[("median", "mean")]
