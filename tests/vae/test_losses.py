"""The ELBO terms: padded frames ignored, known values of l1 / mse / gaussian, KL and its weight."""

from __future__ import annotations

import math

import pytest
import torch

from vae.losses import elbo_loss, feature_loss, kl_per_dim, reconstruction


def _case() -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    x = torch.zeros(2, 5, 4)
    mask = torch.tensor([[1, 1, 1, 1, 1], [1, 1, 0, 0, 0]], dtype=torch.bool)
    recon = torch.full((2, 5, 4), 0.5)
    return recon, x, mask


def test_padded_frames_do_not_count() -> None:
    recon, x, mask = _case()
    base = reconstruction(recon, x, mask, "mse")
    recon2 = recon.clone()
    recon2[~mask] = 100.0
    x2 = x.clone()
    x2[~mask] = -7.0
    assert torch.equal(reconstruction(recon2, x2, mask, "mse"), base)


@pytest.mark.parametrize("kind,expected", [("mse", 0.25), ("l1", 0.5)])
def test_known_values(kind: str, expected: float) -> None:
    recon, x, mask = _case()
    assert reconstruction(recon, x, mask, kind).item() == pytest.approx(expected)


def test_gaussian_is_the_negative_log_likelihood() -> None:
    recon, x, mask = _case()
    log_sigma = torch.full((4,), math.log(0.5))
    expected = 0.5 * (0.5 / 0.5) ** 2 + math.log(0.5) + 0.5 * math.log(2 * math.pi)
    assert reconstruction(recon, x, mask, "gaussian", log_sigma).item() == pytest.approx(expected)
    with pytest.raises(ValueError, match="log_sigma"):
        reconstruction(recon, x, mask, "gaussian")
    with pytest.raises(ValueError, match="unknown"):
        reconstruction(recon, x, mask, "huber")


def test_k_samples_are_averaged_and_scale_standardises() -> None:
    _, x, mask = _case()
    recon = torch.stack([torch.full((2, 5, 4), 0.2), torch.full((2, 5, 4), 0.4)])
    assert reconstruction(recon, x, mask, "mse").item() == pytest.approx((0.04 + 0.16) / 2)
    scale = torch.full((2, 4), 0.2)
    assert reconstruction(recon[:1], x, mask, "mse", scale=scale).item() == pytest.approx(1.0)


def test_kl_is_zero_at_the_prior_and_matches_closed_form() -> None:
    assert kl_per_dim(torch.zeros(3, 4), torch.zeros(3, 4)).sum().item() == 0.0
    mu, logvar = torch.tensor([[1.0, 0.0]]), torch.tensor([[0.0, math.log(4.0)]])
    per_dim = kl_per_dim(mu, logvar)
    assert per_dim[0].item() == pytest.approx(0.5)
    assert per_dim[1].item() == pytest.approx(0.5 * (4.0 - 1.0 - math.log(4.0)))


def test_feature_loss_compares_means_and_sds_over_valid_frames() -> None:
    x = torch.zeros(1, 6, 4)
    x[0, :4, 0] = torch.tensor([1.0, -1.0, 1.0, -1.0])  # mean 0, SD 1 over the 4 valid frames
    mask = torch.tensor([[1, 1, 1, 1, 0, 0]], dtype=torch.bool)
    assert feature_loss(x.clone(), x, mask).item() == pytest.approx(0.0, abs=1e-6)
    shifted = x + 0.5  # mean error 0.5 on every angle, SDs unchanged
    assert feature_loss(shifted, x, mask).item() == pytest.approx(0.25, abs=1e-6)
    flat = torch.zeros(1, 6, 4)  # SD 0 instead of 1 on angle 0 only: (1^2) / 4 angles
    assert feature_loss(flat, x, mask).item() == pytest.approx(0.25, abs=1e-3)


def test_elbo_names_terms_and_adds_beta_times_the_kl() -> None:
    recon, x, mask = _case()
    out = {"recon": recon, "mu": torch.zeros(2, 3), "logvar": torch.zeros(2, 3)}
    batch = {"x": x, "mask": mask}
    terms = elbo_loss(out, batch, beta=0.5, kind="mse")
    assert set(terms) == {"rc", "kl", "total"}
    assert terms["kl"].item() == 0.0 and terms["total"].item() == pytest.approx(0.25)
    out["mu"] = torch.ones(2, 3)  # KL 0.5 per latent dimension
    terms = elbo_loss(out, batch, beta=0.5, kind="mse")
    assert terms["kl"].item() == pytest.approx(1.5)
    assert terms["total"].item() == pytest.approx(0.25 + 0.5 * 1.5)


def test_sequence_weights_make_every_term_a_weighted_mean() -> None:
    x = torch.zeros(3, 4, 4)
    mask = torch.ones(3, 4, dtype=torch.bool)
    recon = torch.stack([torch.full((4, 4), v) for v in (1.0, 2.0, 3.0)])
    mu = torch.tensor([[1.0], [2.0], [3.0]])
    out = {"recon": recon, "mu": mu, "logvar": torch.zeros(3, 1)}
    plain = elbo_loss(out, {"x": x, "mask": mask}, beta=1.0, kind="mse", feature_weight=1.0)
    ones = elbo_loss(out, {"x": x, "mask": mask, "weight": torch.ones(3)}, beta=1.0, kind="mse", feature_weight=1.0)
    assert all(torch.allclose(plain[k], ones[k]) for k in plain)  # weights of 1: the plain mean
    weight = torch.tensor([1.0, 0.5, 0.5])
    weighted = elbo_loss(out, {"x": x, "mask": mask, "weight": weight}, beta=1.0, kind="mse", feature_weight=1.0)
    # mse 1, 4, 9 and feature error (mean offset) 1, 4, 9 per sequence; KL 0.5 mu^2: 0.5, 2, 4.5
    assert weighted["rc"].item() == pytest.approx(2 * (1 + 0.5 * 4 + 0.5 * 9) / 2)
    assert weighted["kl"].item() == pytest.approx((0.5 + 0.5 * 2 + 0.5 * 4.5) / 2)
    assert reconstruction(recon, x, mask, "mse", weight=torch.tensor([1.0, 1e-9, 1e-9])).item() == pytest.approx(1.0)
