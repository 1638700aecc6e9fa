"""The learner's channels beyond the paper: the forearm's side and the hands per frame, encoded, decoded, judged."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from evaluation.intervals import ShareIntervals, flag_shares
from experiments.run.channels import FLAG_CHANNELS, Channels, calibrated_flags
from pepper_sim.files.motion_file import Motions
from pepper_sim.files.pose_angles import picture_error_pct
from vae.data import normalize


def _frontal() -> Motions:
    t = np.linspace(0.0, 1.0, 20)
    up = np.stack([20 + 150 * t, -40 + 80 * t, -20 - 150 * t, 40 - 80 * t], axis=1)  # elbows change side midway
    hands = np.stack([t > 0.3, t > 0.6], axis=1)
    return Motions.from_sequences([up.astype(np.float32)], ["up"], hand_open=[hands], representation="frontal")


def test_the_dataset_path_is_the_papers_learner_input() -> None:
    m = Motions.from_sequences([np.array([[10.0, -20.0, -30.0, 40.0]] * 3, np.float32)], ["wave"])
    channels = Channels.of("auto", m.representation)
    assert not channels.flags and channels.width == 4
    np.testing.assert_array_equal(channels.encode(m, 0), normalize(m.sequence(0)))
    assert Channels.of("on", "dataset").flags and not Channels.of("off", "frontal").flags


def test_frontal_motions_round_trip_through_the_channels() -> None:
    m = _frontal()
    channels = Channels.of("auto", m.representation)
    x = channels.encode(m, 0)
    assert x.shape == (20, 4 + len(FLAG_CHANNELS))
    np.testing.assert_array_equal(x[:, 4], m.sequence(0)[:, 1] <= 0)  # raised: the left elbow column <= 0
    np.testing.assert_array_equal(x[:, 6:], m.hand_open[0])
    deg, flags = channels.decode(x[None], np.array([20]))
    np.testing.assert_allclose(deg[0], m.sequence(0), atol=1e-4)
    np.testing.assert_array_equal(flags[0, :, 2:], m.hand_open[0])


def test_calibrated_flags_keep_the_share_where_a_threshold_would_not() -> None:
    p = np.full((1, 30, 1), 0.45)  # a hand open in 45 % of the frames at random: the learner's mean
    p[0, 10:20] = 0.55
    flags = calibrated_flags(p, np.array([30]))
    assert flags.sum() == 14 and flags[0, 10:20].all()  # round(13.5) = 14 frames, the likeliest first
    assert (p >= 0.5).sum() == 10
    padded = calibrated_flags(np.ones((1, 5, 1)), np.array([3]))
    assert padded[0, :, 0].tolist() == [True, True, True, False, False]


def test_share_intervals_fit_widen_and_name_the_flag() -> None:
    flags = np.zeros((3, 10, 2), bool)
    flags[0, :4, 1] = flags[1, :6, 1] = flags[2, :5, 1] = True
    lengths = np.array([10, 10, 10])
    shares = ShareIntervals.fit(flags, lengths, ["a"] * 3, ("forearm", "hand"))
    np.testing.assert_allclose(shares.low, [[0.0, 0.4]])
    np.testing.assert_allclose(shares.high, [[0.0, 0.6]])
    np.testing.assert_allclose(flag_shares(flags, lengths)[:, 1], [0.4, 0.6, 0.5])
    probe = np.zeros((2, 10, 2), bool)
    probe[0, :9, 1] = True  # hand open 90 %: outside even at easy (0.6 + 0.25 * 0.2 + 0.1)
    probe[1, :7, 1] = True  # 70 %: inside at medium (0.6 + 0.03 + 0.1)
    assert shares.accepts("a", probe, lengths[:2], "medium").tolist() == [False, True]
    assert shares.accepts("a", probe, lengths[:2], "easy", name="forearm").tolist() == [True, True]
    with pytest.raises(ValueError, match="label"):
        shares.accepts("b", probe, lengths[:2], "medium")


def test_picture_error_counts_a_forearm_on_the_wrong_side() -> None:
    asked = np.array([[90.0, -60.0, -90.0, 60.0]])  # arms out, forearms raised
    folded_down = np.array([[90.0, 60.0, -90.0, -60.0]])  # the same unsigned angles, forearms lowered
    assert picture_error_pct(asked, asked)[0] == pytest.approx(0.0)
    assert picture_error_pct(asked, folded_down)[0] == pytest.approx(100.0 * np.sqrt(3) / 2, rel=1e-6)


def test_arms_over_the_head_are_judged_and_performed_with_the_hands() -> None:
    """Arms raised to about 170 deg: the demonstrator draws them, the judge fits them, the robot shows them."""
    from experiments.run.judge import Judge, execute
    from experiments.run.state import MotorRange
    from pepper_sim.demonstrator import Demonstrator
    from pepper_sim.sim.simulator import PepperSimulator

    demonstrator = Demonstrator(seed=0)  # the shipped arms_up: both arms raised to about 170 deg and held
    try:
        motions = demonstrator.perform("arms_up", 4)
    finally:
        demonstrator.close()
    motions = replace(motions, split=np.array(["train"] * 3 + ["test"]))
    judge = Judge.from_motions(motions, "test")
    assert judge.channels.flags and judge.shares is not None
    train = motions.where(split="train")
    assert np.abs(train.angles_deg[..., [0, 2]]).max() > 160  # both shoulders well past horizontal
    samples = {"arms_up": (train.angles_deg, train.lengths, judge.channels.flags_of(train))}
    out = execute(judge, samples, 3, "3d", PepperSimulator(), MotorRange())["arms_up"]
    assert out["safety"]["safe_fraction"] == 1.0
    assert out["picture"]["median_pct"] < 5.0  # the robot shows the person's picture, arms overhead included
    assert out["hands"] == 1.0 and out["forearm"] == 1.0


def test_the_icdl_data_keeps_the_papers_learner(icdl_dir) -> None:
    from experiments.run.config import RunConfig
    from experiments.run.judge import Judge
    from experiments.run.session import build_learner
    from pepper_sim.files.importers import load_icdl2022

    judge = Judge.from_motions(load_icdl2022(icdl_dir), "icdl")
    assert judge.channels == Channels(False, "dataset") and judge.shares is None
    cfg = RunConfig(data=str(icdl_dir))
    assert build_learner(cfg, judge.channels).model_cfg == build_learner(cfg).model_cfg
    assert build_learner(cfg, Channels.of("on", "dataset")).model_cfg.flag_channels == FLAG_CHANNELS


def test_frontal_runs_fit_the_phase_net_of_amplitude_unless_the_run_names_the_setting() -> None:
    from experiments.run.config import RunConfig
    from experiments.run.session import learner_configs
    from vae.config import ModelConfig

    def fit(cfg: RunConfig, channels: Channels | None) -> str:
        return learner_configs(cfg, channels)["model"].phase_fit

    assert ModelConfig().phase_fit == "template"
    assert fit(RunConfig(), Channels.of("auto", "frontal")) == "affine"
    assert fit(RunConfig(), Channels.of("on", "dataset")) == "template"  # the dataset keeps the paper's, flags or not
    assert fit(RunConfig(), None) == "template"
    assert fit(RunConfig(learner={"model": {"phase_fit": "template"}}), Channels.of("auto", "frontal")) == "template"


def test_frontal_runs_spread_the_samples_mean_poses_unless_the_run_names_the_setting() -> None:
    from experiments.run.config import RunConfig
    from experiments.run.session import FRONTAL_POSE_SPREAD, learner_configs

    def spread(cfg: RunConfig, channels: Channels | None) -> float:
        return learner_configs(cfg, channels)["model"].pose_spread

    assert FRONTAL_POSE_SPREAD > 0 and spread(RunConfig(), Channels.of("auto", "frontal")) == FRONTAL_POSE_SPREAD
    assert spread(RunConfig(), Channels.of("on", "dataset")) == spread(RunConfig(), None) == 0.0  # the paper's
    assert spread(RunConfig(learner={"model": {"pose_spread": 0.0}}), Channels.of("auto", "frontal")) == 0.0


def test_a_frontal_run_started_before_the_affine_fit_resumes_with_its_template_fit() -> None:
    from pathlib import Path

    from experiments.errors import ExperimentError
    from experiments.run.config import RunConfig
    from experiments.run.session import check_agreement, learner_configs
    from experiments.run.state import RunState
    from vae.strategies import make_strategy

    cfg, frontal = RunConfig(), Channels.of("auto", "frontal")
    configs = learner_configs(cfg, frontal)
    former = make_strategy(cfg.strategy, replace(configs["model"], phase_fit="template"), configs["train"],
                           configs["replay"], seed=cfg.seed)
    check_agreement(cfg, RunState(), former, Path("run_config.json"), Path("learner"), frontal)  # no error
    with pytest.raises(ExperimentError, match="field 'model' disagrees"):
        check_agreement(RunConfig(learner={"model": {"phase_fit": "affine"}}), RunState(), former,
                        Path("run_config.json"), Path("learner"), frontal)


def test_a_baseline_run_started_at_the_former_kl_weight_resumes_with_it() -> None:
    from pathlib import Path

    from experiments.errors import ExperimentError
    from experiments.run.config import RunConfig
    from experiments.run.session import check_agreement, learner_configs
    from experiments.run.state import RunState
    from vae.strategies import make_strategy

    cfg, frontal = RunConfig(strategy="joint"), Channels.of("auto", "frontal")
    configs = learner_configs(cfg, frontal)
    former = make_strategy("joint", configs["model"], replace(configs["train"], beta=1e-2), configs["replay"],
                           seed=cfg.seed)
    assert make_strategy("joint", *configs.values()).train_cfg.beta == 1.0 != former.train_cfg.beta
    check_agreement(cfg, RunState(), former, Path("run_config.json"), Path("learner"), frontal)  # no error
    with pytest.raises(ExperimentError, match="field 'train' disagrees"):
        check_agreement(RunConfig(strategy="joint", learner={"train": {"beta": 1.0}}), RunState(), former,
                        Path("run_config.json"), Path("learner"), frontal)
