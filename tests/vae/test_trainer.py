"""The online trainer: N updates per presented batch, optimisers, determinism and RNG isolation."""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Callable

import pytest
import torch

from tests.helpers.learner_data import SMALL_MODEL, SMALL_TRAIN, demos
from vae.config import ConfigError, TrainConfig, resolve
from vae.data import make_batch
from vae.errors import VaeError
from vae.model import SequenceVAE
from vae.trainer import OnlineTrainer, RngState, loss_terms


def _trainer(seed: int = 0, **train) -> OnlineTrainer:
    torch.manual_seed(seed)
    model = SequenceVAE(SMALL_MODEL, n_classes=1)
    return OnlineTrainer(model, resolve("naive", train=dataclasses.replace(SMALL_TRAIN, **train))[1], seed=seed)


def _fixed(seq) -> Callable[[int], dict[str, torch.Tensor]]:
    batch = make_batch([seq], [0])
    return lambda r: batch


def _run(trainer: OnlineTrainer, n: int = 4, reps: int = 3) -> list[dict[str, float]]:
    return [trainer.present(_fixed(d), reps) for d in demos(1, n)]


@pytest.mark.parametrize("optimizer,lr", [("adam", 2e-3), ("sgd", 0.05), ("adabelief", 2e-3)])
def test_each_optimiser_learns_a_repeated_demo(optimizer: str, lr: float) -> None:
    trainer = _trainer(optimizer=optimizer, lr=lr)
    batch = make_batch(demos(2, 1), [0])
    first = trainer.present(lambda r: batch, 1)["rc"]
    trainer.present(lambda r: batch, 150)
    last = trainer.present(lambda r: batch, 1)["rc"]
    assert last < 0.5 * first


def test_present_makes_exactly_n_updates_and_reports_means() -> None:
    trainer = _trainer()
    batch = make_batch(demos(3, 1), [0])
    seen = []
    terms = trainer.present(lambda r: seen.append(r) or batch, 4)
    assert seen == [0, 1, 2, 3]
    assert set(terms) == {"rc", "kl", "total"}
    assert trainer.optimizer.state[trainer.model.embed.weight]["step"].item() == 4


def test_same_seed_same_numbers_and_other_seed_differs() -> None:
    a, b, c = _run(_trainer(0)), _run(_trainer(0)), _run(_trainer(1))
    assert a == b
    assert a != c


def test_global_rng_use_between_updates_changes_nothing() -> None:
    ref = _run(_trainer(0))
    trainer = _trainer(0)
    out = []
    for d in demos(1, 4):
        torch.rand(1000)  # someone else's random draws between presentations
        out.append(trainer.present(_fixed(d), 3))
    assert out == ref


def test_rng_state_restores_the_callers_stream() -> None:
    torch.manual_seed(5)
    expected = torch.rand(3)
    torch.manual_seed(5)
    rng = RngState(0)
    with rng.active():
        inside = torch.rand(2)
    assert torch.equal(torch.rand(3), expected)
    with RngState(0).active():
        assert torch.equal(torch.rand(2), inside)


def test_add_class_grows_the_optimiser_and_trains_the_new_row() -> None:
    trainer = _trainer()
    row = trainer.add_class()
    assert row == 1 and [g["name"] for g in trainer.optimizer.param_groups] == ["body", "output", "class0", "class1"]
    before = trainer.model.class_bias[0].detach().clone()
    batch = make_batch(demos(4, 1), [1])
    trainer.present(lambda r: batch, 3)
    assert torch.equal(trainer.model.class_bias[0].detach(), before)  # row 0 got no gradient
    assert trainer.model.class_bias[1].abs().sum() > 0


def test_threads_setting_is_applied() -> None:
    _trainer(threads=1)
    assert torch.get_num_threads() == 1


@pytest.mark.parametrize("field,value", [("optimizer", "rmsprop"), ("lr", 0.0), ("lr", float("nan")),
                                         ("batch_size", 0), ("repetitions", 0), ("k_samples", 1.5),
                                         ("recon", "huber"), ("beta", -1.0), ("threads", 0),
                                         ("lr_decay_demos", -1.0)])
def test_train_config_rejects_bad_values(field: str, value: object) -> None:
    with pytest.raises(ConfigError, match=field):
        TrainConfig(**{field: value})


def test_a_diverging_update_stops_with_a_clear_error() -> None:
    trainer = _trainer()
    batch = make_batch([demos(2, 1)[0] * 1e30], [0])  # squares overflow float32
    before = trainer.model.embed.weight.detach().clone()
    with pytest.raises(VaeError, match="non-finite loss"):
        trainer.present(lambda r: batch, 3)
    assert torch.equal(trainer.model.embed.weight.detach(), before)  # no step was taken


@pytest.mark.parametrize("decay", [4.0, 0.0])
def test_the_schedule_sets_each_named_group_from_the_class_demo_index(decay: float) -> None:
    trainer = _trainer(lr=2e-3, output_lr_scale=5.0, lr_decay_demos=decay)
    trainer.add_class()
    factor = 1.0 if decay == 0 else 1 / (1 + 6 / decay)  # the 7th demonstration of its class
    seen = []
    batch = make_batch(demos(4, 1), [1])
    trainer.present(lambda r: seen.append({g["name"]: g["lr"] for g in trainer.optimizer.param_groups}) or batch, 2,
                    demo=6)
    expected = {"body": 2e-3 * factor, "output": 1e-2 * factor, "class0": 2e-3 * factor, "class1": 2e-3 * factor}
    assert seen == [pytest.approx(expected)] * 2
    trainer.present(lambda r: batch, 1)  # demo 0: the full rates
    assert [g["lr"] for g in trainer.optimizer.param_groups] == pytest.approx([2e-3, 1e-2, 2e-3, 2e-3])


def test_the_moving_average_follows_the_weights_and_samples() -> None:
    trainer = _trainer(ema_decay=0.75)
    before = [p.detach().clone() for p in trainer.average.parameters()]
    trainer.present(_fixed(demos(4, 1)[0]), 1)
    for old, avg, new in zip(before, trainer.average.parameters(), trainer.model.parameters(), strict=True):
        torch.testing.assert_close(avg, 0.75 * old + 0.25 * new.detach())
    assert trainer.sampler is trainer.average
    torch.testing.assert_close(trainer.average.stat_scale, trainer.model.stat_scale)
    plain = _trainer(ema_decay=0.0)
    assert plain.average is None and plain.sampler is plain.model


def test_weights_and_gradients_live_in_one_buffer_and_clip_like_torch() -> None:
    trainer = _trainer(grad_clip=1e-3)
    params = list(trainer.model.parameters())
    start, size = trainer._flat.data_ptr(), trainer._flat.numel() * trainer._flat.element_size()
    assert all(start <= p.data_ptr() < start + size and p.grad.data_ptr() != p.data_ptr() for p in params)
    assert sum(p.numel() for p in params) == trainer._flat.numel()
    batch = make_batch(demos(4, 1), [0])
    reference = copy.deepcopy(trainer.model).train()
    for p in reference.parameters():
        p.grad = None
    state = trainer.rng.state.clone()
    trainer.present(lambda r: batch, 1)
    outer = torch.get_rng_state()
    torch.set_rng_state(state)
    out = reference(batch, trainer.cfg.k_samples)
    torch.set_rng_state(outer)
    loss_terms(reference, out, batch, trainer.cfg)["total"].backward()
    torch.nn.utils.clip_grad_norm_(list(reference.parameters()), 1e-3)
    expected = torch.cat([torch.zeros(p.numel()) if p.grad is None else p.grad.reshape(-1)
                          for p in reference.parameters()])
    assert expected.norm() == pytest.approx(1e-3, rel=1e-4)  # the clip was active
    torch.testing.assert_close(trainer._grad, expected, atol=1e-9, rtol=1e-5)
