"""The ELBO of the paper's eq. 1: reconstruction over valid frames only, plus beta times KL.

Beyond the paper (off unless the model has flag channels): the 0/1 flag channels after the angles (the forearm's
side, the hand open) are scored apart from rc, one named term per flag name, the squared error per valid frame
(not standardised: a flag's class scale can be near 0), weighted by ``flag_weight`` into the total.
"""

from __future__ import annotations

import math

import torch

from vae.errors import VaeError


def reconstruction(recon: torch.Tensor, x: torch.Tensor, mask: torch.Tensor, kind: str,
                   log_sigma: torch.Tensor | None = None, scale: torch.Tensor | None = None,
                   weight: torch.Tensor | None = None) -> torch.Tensor:
    """Mean per valid frame and angle of the reconstruction error, averaged over the K samples.

    ``recon`` is (K, B, T, F) (or (B, T, F)), ``x`` (B, T, F), ``mask`` (B, T) True = valid. Padded frames
    contribute nothing. ``kind``: ``l1``, ``mse`` or ``gaussian`` (negative log-likelihood with the per-angle
    ``log_sigma``, constant included). ``scale`` (B, F), if given, divides the residuals (standardised error).
    ``weight`` (B,), if given, weighs each sequence's frames (a weighted mean).
    """
    if recon.dim() == 3:
        recon = recon[None]
    diff = recon - x[None]
    if scale is not None:
        diff = diff / scale[None, :, None, :]
    if kind == "mse":
        err = diff.square()
    elif kind == "l1":
        err = diff.abs()
    elif kind == "gaussian":
        if log_sigma is None:
            raise VaeError("gaussian reconstruction needs log_sigma")
        err = 0.5 * (diff / log_sigma.exp()).square() + log_sigma + 0.5 * math.log(2 * math.pi)
    else:
        raise VaeError(f"unknown reconstruction loss {kind!r} (l1, mse, gaussian)")
    w = mask.to(err.dtype)
    if weight is not None:
        w = w * weight[:, None]
    w = w[None, :, :, None]
    count = (w.sum() * recon.shape[0] * x.shape[-1]).clamp_min(1.0)
    return (err * w).sum() / count


def moments(x: torch.Tensor, mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-sequence mean and SD over valid frames of (..., B, T, F) -> two (..., B, F) tensors."""
    w = mask.to(x.dtype)[..., None]
    n = w.sum(-2).clamp_min(1.0)
    mean = (x * w).sum(-2) / n
    var = ((x - mean[..., None, :]).square() * w).sum(-2) / n
    return mean, (var + 1e-8).sqrt()


def feature_loss(recon: torch.Tensor, x: torch.Tensor, mask: torch.Tensor,
                 scale: torch.Tensor | None = None, weight: torch.Tensor | None = None) -> torch.Tensor:
    """Squared error between the per-joint mean and SD of reconstructions and inputs (the paper's judge features).

    Mean over K, batch and angles (over the batch weighted by ``weight`` (B,) when given); divided by ``scale``
    (B, F) squared when given.
    """
    if recon.dim() == 3:
        recon = recon[None]
    mr, sr = moments(recon, mask)
    mx, sx = moments(x, mask)
    err = (mr - mx[None]).square() + (sr - sx[None]).square()
    if scale is not None:
        err = err / scale[None].square()
    return err.mean() if weight is None else weighted_mean(err.mean((0, 2)), weight)


def weighted_mean(values: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """Mean of (B, ...) ``values`` over the batch, weighted by (B,) ``weight``."""
    w = weight.reshape(-1, *([1] * (values.dim() - 1)))
    return (values * w).sum(0) / weight.sum().clamp_min(1e-12)


def kl_per_dim(mu: torch.Tensor, logvar: torch.Tensor, weight: torch.Tensor | None = None) -> torch.Tensor:
    """(latent,) KL(q(z|x) || N(0, I)) of each latent dimension, mean over the batch (weighted by ``weight`` (B,)
    when given; the ELBO's KL is the sum)."""
    kl = -0.5 * (1 + logvar - mu.square() - logvar.exp())
    return kl.mean(0) if weight is None else weighted_mean(kl, weight)


def flag_terms(recon: torch.Tensor, x: torch.Tensor, mask: torch.Tensor, names: tuple[str, ...],
               weight: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
    """{name: mean squared error per valid frame of the flag channels of that name}; the flags are the last
    ``len(names)`` channels of (K, B, T, F) ``recon`` and (B, T, F) ``x``."""
    first = x.shape[-1] - len(names)
    return {name: reconstruction(recon[..., [first + i for i, n in enumerate(names) if n == name]],
                                 x[..., [first + i for i, n in enumerate(names) if n == name]], mask, "mse",
                                 weight=weight)
            for name in dict.fromkeys(names)}


def elbo_loss(out: dict[str, torch.Tensor], batch: dict[str, torch.Tensor], *, beta: float, kind: str,
              log_sigma: torch.Tensor | None = None, scale: torch.Tensor | None = None,
              feature_weight: float = 0.0, flags: tuple[str, ...] = (),
              flag_weight: float = 1.0) -> dict[str, torch.Tensor]:
    """Named terms ``rc``, ``kl`` and ``total = rc + beta * kl`` of a forward pass on ``batch``.

    With ``feature_weight`` > 0, ``rc`` also holds that weight times `feature_loss`. An optional ``batch["weight"]``
    (B,) weighs each sequence in every term. ``flags``: names of the last channels (`flag_terms`): rc and the
    features leave them out, each name is a term of its own and ``total`` adds ``flag_weight`` times their sum.
    """
    weight = batch.get("weight")
    recon, x = out["recon"], batch["x"]
    if flags:
        n = x.shape[-1] - len(flags)
        recon, x = recon[..., :n], x[..., :n]
        scale = None if scale is None else scale[..., :n]
        log_sigma = None if log_sigma is None else log_sigma[:n]
    rc = reconstruction(recon, x, batch["mask"], kind, log_sigma, scale, weight)
    if feature_weight > 0:
        rc = rc + feature_weight * feature_loss(recon, x, batch["mask"], scale, weight)
    kl = kl_per_dim(out["mu"], out["logvar"], weight).sum()
    if not flags:
        return {"rc": rc, "kl": kl, "total": rc + beta * kl}
    named = flag_terms(out["recon"], batch["x"], batch["mask"], flags, weight)
    return {"rc": rc, "kl": kl, **named, "total": rc + flag_weight * sum(named.values()) + beta * kl}
