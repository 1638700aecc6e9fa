"""Flag channels of the learner (beyond the paper): their own named loss terms, learned per frame, off by default."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vae.config import ConfigError, ModelConfig
from vae.losses import elbo_loss
from vae.strategies import make_strategy

FLAGS = ("forearm", "forearm", "hand", "hand")


def _batch(flags: bool) -> tuple[dict, dict]:
    width = 8 if flags else 4
    x = torch.zeros(2, 5, width)
    x[..., 4:] = 1.0
    mask = torch.tensor([[1, 1, 1, 1, 1], [1, 1, 1, 0, 0]], dtype=torch.bool)
    out = {"recon": torch.full((1, 2, 5, width), 0.5), "mu": torch.zeros(2, 3), "logvar": torch.zeros(2, 3)}
    return out, {"x": x, "mask": mask}


def test_flag_terms_are_named_apart_from_rc() -> None:
    out, batch = _batch(True)
    terms = elbo_loss(out, batch, beta=0.1, kind="mse", flags=FLAGS, flag_weight=2.0)
    assert set(terms) == {"rc", "kl", "forearm", "hand", "total"}
    assert terms["rc"].item() == pytest.approx(0.25)  # the 4 angles: (0.5 - 0)^2
    assert terms["forearm"].item() == pytest.approx(0.25) and terms["hand"].item() == pytest.approx(0.25)
    assert terms["total"].item() == pytest.approx(0.25 + 2.0 * 0.5)


def test_without_flags_the_terms_are_the_papers() -> None:
    out, batch = _batch(False)
    terms = elbo_loss(out, batch, beta=0.1, kind="mse")
    assert set(terms) == {"rc", "kl", "total"}
    assert torch.equal(terms["total"], terms["rc"] + 0.1 * terms["kl"])


def test_flag_names_are_checked() -> None:
    assert ModelConfig().flag_channels == ()
    with pytest.raises(ConfigError, match="flag_channels"):
        ModelConfig(n_features=4, flag_channels=FLAGS)
    with pytest.raises(ConfigError, match="flag_channels"):
        ModelConfig(n_features=8, flag_channels=("rc", "kl", "hand", "hand"))


def test_a_flag_that_flips_mid_sequence_is_learned_per_frame() -> None:
    """One class whose hand opens in the second half of every demonstration: the samples open it there."""
    rng = np.random.default_rng(0)
    demos = []
    for _ in range(6):
        t = np.linspace(0, 1, 30)
        angles = np.stack([0.3 + 0.1 * np.sin(6 * t + rng.random()), -0.2 + 0.05 * t, -0.3 + 0 * t, 0.2 + 0 * t], 1)
        flags = np.stack([np.ones(30), np.ones(30), t > 0.5, t > 0.5], 1)
        demos.append(np.concatenate([angles, flags], 1).astype(np.float32))
    learner = make_strategy("class-specific", ModelConfig(n_features=8, flag_channels=FLAGS), seed=0)
    for demo in demos:
        losses = learner.observe([demo], "open_late")
    assert {"forearm", "hand"} <= set(losses)
    x, _ = learner.sample("open_late", 20, seed=1, lengths=np.full(20, 30))
    hands = x[:, :, 6:8].mean(axis=(0, 2))
    assert hands[:10].mean() < 0.3 and hands[-10:].mean() > 0.7
