"""The four incremental strategies: which model trains, what replay holds, sampling and errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from evaluation.diversity import mean_pairwise_distance
from tests.helpers.learner_data import SMALL_MODEL, SMALL_TRAIN, demos
from vae.config import ConfigError, StrategyConfig, TrainConfig
from vae.errors import VaeError
from vae.strategies import Strategy, make_strategy


class Recorder:
    """An accept filter that passes every other sample and records what it judged."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, int]] = []

    def __call__(self, label: str, x: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        assert x.ndim == 3 and x.shape[0] == lengths.shape[0] and x.shape[2] == 4
        self.calls.append((label, len(lengths)))
        return np.arange(len(lengths)) % 2 == 0


def _strategy(name: str, accept=None, **strategy):
    return make_strategy(name, SMALL_MODEL, SMALL_TRAIN, StrategyConfig(**strategy), accept=accept, seed=3)


def test_paper_defaults_are_resolved_per_strategy() -> None:
    cs, naive = make_strategy("class-specific"), make_strategy("naive")
    assert (cs.model_cfg.latent_dim, cs.train_cfg.repetitions) == (12, 10)
    assert (naive.model_cfg.latent_dim, naive.train_cfg.repetitions) == (16, 10)
    assert (cs.train_cfg.lr_decay_demos, naive.train_cfg.lr_decay_demos) == (1.0, 2.0)
    assert (cs.train_cfg.output_lr_scale, naive.train_cfg.output_lr_scale) == (10.0, 6.0)
    assert (cs.train_cfg.betas, cs.strategy_cfg.retrain_repetitions) == ((0.0, 0.9), 10)
    assert make_strategy("naive", train_cfg=TrainConfig(lr_decay_demos=0.0)).train_cfg.lr_decay_demos == 0.0
    with pytest.raises(ConfigError, match="strategy"):
        make_strategy("ewc")


def test_spelled_out_defaults_build_the_same_strategy_as_unset_ones() -> None:
    unset = make_strategy("replay-after", dataclasses.replace(SMALL_MODEL, latent_dim=None), SMALL_TRAIN, seed=3)
    spelled = make_strategy("replay-after", dataclasses.replace(SMALL_MODEL, latent_dim=16),
                            dataclasses.replace(SMALL_TRAIN, lr_decay_demos=2.0, betas=[0, 0.9]),
                            StrategyConfig(retrain_repetitions=2), seed=3)
    assert (spelled.model_cfg, spelled.train_cfg, spelled.strategy_cfg) == (
        unset.model_cfg, unset.train_cfg, unset.strategy_cfg)
    for s in (unset, spelled):
        s.observe(demos(0, 1), "wave")
        s.observe(demos(1, 1, offset=-0.3), "fly")
        s.end_class("fly")
    np.testing.assert_array_equal(spelled.sample("wave", 4, seed=1)[0], unset.sample("wave", 4, seed=1)[0])


def test_class_specific_keeps_one_vae_per_class() -> None:
    s = _strategy("class-specific")
    s.observe(demos(0, 1), "wave")
    before = s.sample("wave", 5, seed=1)
    s.observe(demos(1, 1, offset=-0.3), "fly")
    after = s.sample("wave", 5, seed=1)
    assert s.classes == ["wave", "fly"] and len(s.learners) == 2
    np.testing.assert_array_equal(before[0], after[0])


def test_naive_shares_one_vae_and_forgets() -> None:
    s = _strategy("naive")
    s.observe(demos(0, 1), "wave")
    before = s.sample("wave", 5, seed=1)
    s.observe(demos(1, 1, offset=-0.3), "fly")
    after = s.sample("wave", 5, seed=1)
    assert len(s.learners) == 1 and s.learners[0].labels == ["wave", "fly"]
    assert not np.array_equal(before[0], after[0])


def test_replay_continuous_replays_earlier_classes_through_the_filter() -> None:
    accept = Recorder()
    s = _strategy("replay-continuous", accept, replay_ratio=2.0, candidates_per_sample=3)
    s.observe(demos(0, 1), "wave")
    assert accept.calls == [] and s.snapshot is None
    batches = []
    original = s.batch
    s.batch = lambda seqs, rows, shifts=None: batches.append(rows) or original(seqs, rows, shifts)
    s.observe(demos(1, 1, offset=-0.3), "fly")
    # one filter call per update, 2 wanted x 3 candidates; 1 new demo + 2 accepted replays per batch
    assert accept.calls == [("wave", 6)] * SMALL_TRAIN.repetitions
    assert batches == [[1]] + [[1, 0, 0]] * SMALL_TRAIN.repetitions  # first the demo alone: its phase alignment
    assert s.snapshot_labels == ["wave"]
    assert all(not p.requires_grad for p in s.snapshot.parameters())


def test_a_fractional_replay_ratio_replays_a_class_in_that_share_of_the_updates() -> None:
    s = _strategy("replay-continuous", None, replay_ratio=0.25)
    s.observe(demos(0, 1), "wave")
    s.observe(demos(1, 1, offset=-0.3), "fly")
    with s.learners[0].trainer.rng.active():
        counts = [len(s.replayed(1)[0]) for _ in range(400)]
    assert set(counts) == {0, 1} and 0.15 <= np.mean(counts) <= 0.35  # about a quarter of the updates
    s.strategy_cfg = dataclasses.replace(s.strategy_cfg, replay_ratio=1.0)
    assert [len(s.replayed(1)[0]) for _ in range(3)] == [1, 1, 1]
    s.strategy_cfg = dataclasses.replace(s.strategy_cfg, replay_ratio=0.0)
    assert s.replayed(1) == ([], [], [])


def test_replayed_samples_weigh_replay_weight_in_new_updates_and_fully_in_rehearsal() -> None:
    s = _strategy("replay-continuous", None, replay_weight=0.25)
    s.observe(demos(0, 1), "wave")
    trainer = s.learners[0].trainer
    weights = []
    original = trainer._update
    trainer._update = lambda batch: weights.append(batch.get("weight")) or original(batch)
    s.observe(demos(1, 1, offset=-0.3), "fly")
    assert len(weights) == SMALL_TRAIN.repetitions
    assert all(w.tolist() == [1.0, 0.25] for w in weights)  # the fly demo, then one wave replay
    weights.clear()
    assert s.rehearse(["wave"], 2, demos(1, 1, offset=-0.3), "fly") == 2
    assert weights == [None, None]  # rehearsal is for the old class: its samples weigh in full
    even = _strategy("replay-continuous", None, replay_weight=1.0)
    even.observe(demos(0, 1), "wave")
    assert "weight" not in even.joined(demos(1, 1), [1], None, demos(0, 1), [0], [0.0], 1.0)


def test_replay_snapshot_is_frozen_while_the_model_trains() -> None:
    s = _strategy("replay-continuous")
    s.observe(demos(0, 1), "wave")
    s.observe(demos(1, 1, offset=-0.3), "fly")
    frozen = {k: v.clone() for k, v in s.snapshot.state_dict().items()}
    s.observe(demos(2, 1, offset=-0.3), "fly")
    for k, v in s.snapshot.state_dict().items():
        assert torch.equal(v, frozen[k])


def test_rehearse_trains_an_earlier_class_on_accepted_snapshot_samples_beside_the_new_demo() -> None:
    accept = Recorder()
    s = _strategy("replay-continuous", accept)
    s.observe(demos(0, 1), "wave")
    assert s.rehearse(["wave"], 3, demos(0, 1), "wave") == 0  # no snapshot yet: nothing to rehearse from
    s.observe(demos(1, 1, offset=-0.3), "fly")
    assert s.rehearse(["fly"], 3, demos(1, 1, offset=-0.3), "fly") == 0  # the class being taught is not in the snapshot
    accept.calls.clear()
    batches = []
    original = s.batch
    s.batch = lambda seqs, rows, shifts=None: batches.append(rows) or original(seqs, rows, shifts)
    before = s.sample("wave", 5, seed=1)[0]
    assert s.rehearse(["wave"], 3, demos(1, 1, offset=-0.3), "fly", per_update=2) == 3
    assert accept.calls == [("wave", 8)] * 3  # 2 wanted x 4 candidates per update
    assert batches == [[1]] + [[1, 0, 0]] * 3  # the fly demo's alignment, then it beside 2 wave samples
    assert not np.array_equal(before, s.sample("wave", 5, seed=1)[0])
    s.accept = lambda label, x, lengths: np.zeros(len(lengths), bool)
    assert s.rehearse(["wave"], 3, demos(1, 1, offset=-0.3), "fly") == 0  # nothing accepted: stops at once
    naive = _strategy("naive")
    naive.observe(demos(0, 1), "wave")
    naive.observe(demos(1, 1, offset=-0.3), "fly")
    assert naive.rehearse(["wave"], 3, demos(1, 1, offset=-0.3), "fly") == 0  # no snapshot to rehearse from


def test_rehearse_trains_every_slipping_class_in_the_same_updates() -> None:
    """Two slipping classes cost the new demo as many extra updates as one: both sit in each rehearsal batch."""
    s = _strategy("replay-continuous", Recorder())
    s.observe(demos(0, 1), "wave")
    s.observe(demos(1, 1, offset=-0.3), "fly")
    s.observe(demos(2, 1, offset=0.1), "clap")
    batches = []
    original = s.batch
    s.batch = lambda seqs, rows, shifts=None: batches.append(rows) or original(seqs, rows, shifts)
    assert s.rehearse(["wave", "fly"], 2, demos(2, 1, offset=0.1), "clap", per_update=2) == 2
    assert batches == [[2]] + [[2, 0, 0, 1, 1]] * 2  # the clap demo's alignment, then it beside 2 of each class
    assert s.rehearse(["wave", "clap"], 1, demos(2, 1, offset=0.1), "clap") == 1  # the taught class is not drawn
    assert batches[-1] == [2, 0, 0]


def test_a_pose_spread_lets_the_samples_mean_poses_vary_like_the_demonstrations(tmp_path) -> None:
    """The demonstrations' mean poses spread 0.05 (9 degrees); the learner's own samples far less."""
    rng = np.random.default_rng(4)
    shown = [d + rng.normal(0.0, 0.05, (1, 4)).astype(np.float32) for d in demos(5, 12)]
    spreads = {}
    for spread in (0.0, 1.0):
        s = make_strategy("replay-continuous", dataclasses.replace(SMALL_MODEL, pose_spread=spread), SMALL_TRAIN,
                          StrategyConfig(), seed=3)
        for d in shown:
            s.observe([d], "wave")
        x, lengths = s.sample("wave", 200, seed=1)
        mask = torch.arange(x.shape[1])[None, :] < torch.as_tensor(lengths)[:, None]
        spreads[spread] = s.learners[0].model.mean_poses(torch.as_tensor(x), mask).std(0)
    assert (spreads[0.0] < 0.03).all()
    assert spreads[1.0].numpy() == pytest.approx([0.05] * 4, rel=0.4)
    s.save(tmp_path / "ckpt")
    again = Strategy.load(tmp_path / "ckpt")
    np.testing.assert_array_equal(again.sample("wave", 8, seed=2)[0], s.sample("wave", 8, seed=2)[0])


def test_replay_after_trains_alone_then_retrains_at_end_class() -> None:
    accept = Recorder()
    s = _strategy("replay-after", accept)
    s.observe(demos(0, 1), "wave")
    assert s.end_class("wave") == {}  # first class: nothing to replay
    s.observe(demos(1, 1, offset=-0.3), "fly")
    s.observe(demos(2, 1, offset=-0.3), "fly")
    assert accept.calls == []  # no replay while the class trains
    before = s.sample("wave", 5, seed=1)[0]
    terms = s.end_class("fly")
    assert set(terms) == {"rc", "kl", "total"}
    assert len(accept.calls) == 2 * SMALL_TRAIN.repetitions  # every stored demo, N updates each
    assert not np.array_equal(before, s.sample("wave", 5, seed=1)[0])
    assert s.stored == []


def test_sample_lengths_come_from_the_seen_ones_or_are_given() -> None:
    s = _strategy("naive")
    seqs = demos(0, 3)
    s.observe(seqs, "wave")
    x, lengths = s.sample("wave", 50, seed=0)
    assert set(lengths.tolist()) <= {len(q) for q in seqs}
    assert x.shape == (50, lengths.max(), 4)
    for i, n in enumerate(lengths):
        assert np.all(x[i, n:] == 0) and np.all(np.isfinite(x[i, :n]))
    x2, l2 = s.sample("wave", 2, seed=0, lengths=np.array([5, 9]))
    assert x2.shape == (2, 9, 4) and l2.tolist() == [5, 9]
    np.testing.assert_array_equal(s.sample("wave", 50, seed=0)[0], x)


def test_the_inferred_phase_makes_samples_vary_and_temperature_scales_it() -> None:
    spread = {}
    for frames in (0.0, 10.0):
        model = dataclasses.replace(SMALL_MODEL, phase_frames=frames)
        s = make_strategy("class-specific", model, dataclasses.replace(SMALL_TRAIN, repetitions=5), seed=3)
        for q in demos(0, 12):  # random phases
            s.observe([q], "wave")
        for t in (0.0, 1.0):
            x, lengths = s.sample("wave", 50, seed=0, temperature=t)
            spread[frames, t] = mean_pairwise_distance(x * 180, lengths)
    # measured (mean pairwise degrees at T = 0 / 1): without the phase 0.19 / 0.41, with it 0.19 (the lengths
    # differ) / 4.0; the demos themselves 21
    assert spread[10.0, 1.0] > 5 * max(spread[0.0, 1.0], spread[10.0, 0.0])
    assert s.learners[0].model.phase_distribution(0)[1] > 1.0  # the SD of the demos' inferred shifts
    with pytest.raises(ValueError, match="temperature"):
        s.sample("wave", 5, seed=0, temperature=-1.0)


def test_replay_replays_the_snapshot_phase_variety() -> None:
    s = _strategy("replay-continuous")
    for q in demos(0, 6):
        s.observe([q], "wave")
    s.observe(demos(1, 1, offset=-0.3), "fly")
    with s.learners[0].trainer.rng.active():
        seqs, labels, shifts = s.replayed(20)
    assert labels == ["wave"] * 20 and len(seqs) == 20
    assert np.std(shifts) > 0.5 and len(set(shifts)) == 20  # drawn from the phase Gaussian, not one template


def test_reconstruct_and_test_loss() -> None:
    s = _strategy("class-specific")
    seqs = demos(0, 4)
    s.observe(seqs, "wave")
    x, lengths = s.reconstruct(seqs, "wave")
    assert lengths.tolist() == [len(q) for q in seqs] and x.shape[0] == 4
    loss = s.test_loss(seqs, "wave")
    assert set(loss) == {"rc", "kl", "total"} and loss["rc"] > 0


def test_bad_input_is_refused_with_a_clear_error() -> None:
    s = _strategy("naive")
    with pytest.raises(ValueError, match=r"sequences\[0\].*shape"):
        s.observe([np.zeros((10, 3))], "wave")
    with pytest.raises(ValueError, match="non-finite"):
        s.observe([np.full((10, 4), np.nan)], "wave")
    with pytest.raises(ValueError, match="label"):
        s.observe(demos(0, 1), "")
    with pytest.raises(VaeError, match="dance"):
        s.sample("dance", 3, seed=0)
    s.observe(demos(0, 1), "wave")
    with pytest.raises(ValueError, match="lengths"):
        s.sample("wave", 2, seed=0, lengths=np.array([0, 5]))


def test_learning_rate_decays_over_a_class_demonstrations() -> None:
    s = make_strategy("class-specific", SMALL_MODEL, dataclasses.replace(SMALL_TRAIN, lr=1e-3, lr_decay_demos=5.0,
                                                                        output_lr_scale=3.0), seed=0)
    lrs = []
    for seed in range(6):
        s.observe(demos(seed, 1), "wave")
        lrs.append([g["lr"] for g in s.learners[0].trainer.optimizer.param_groups if g["name"] in ("body", "output")])
    assert lrs[0] == pytest.approx([1e-3, 3e-3])
    assert lrs[5] == pytest.approx([0.5e-3, 1.5e-3])  # 6th demo: 1 / (1 + 5 / 5)
    s.observe(demos(9, 1, offset=-0.3), "fly")  # a new class starts again at the full rate
    assert s.learners[1].trainer.optimizer.param_groups[0]["lr"] == pytest.approx(1e-3)


def test_new_class_rows_start_apart_and_the_same_for_a_seed() -> None:
    """Random class-bias rows (ModelConfig.class_bias_init) separate the classes from the first update."""
    def rows(seed: int) -> list[torch.Tensor]:
        s = make_strategy("naive", SMALL_MODEL, dataclasses.replace(SMALL_TRAIN, lr=1e-9), seed=seed)
        s.observe(demos(0, 1), "wave")
        s.observe(demos(1, 1, offset=-0.3), "fly")
        return [p.detach().clone() for p in s.learners[0].model.class_bias]

    a, b, other = rows(0), rows(0), rows(1)
    assert a[0].std() > 0.5 and not torch.allclose(a[0], a[1], atol=0.1)
    for x, y in zip(a, b, strict=True):
        torch.testing.assert_close(x, y)
    assert not torch.allclose(a[1], other[1])
