"""ACTOR-style conditional transformer VAE over variable-length planar arm-angle sequences.

Encoder: linear embedding + sinusoidal positional encoding, a TransformerEncoder with a key-padding
mask (`vae.layers`: the math of torch's) over ACTOR's learnable mu/sigma query tokens and the frames; it is
not told the class. Decoder: memory = projected z + a learned class bias; queries = positional encodings of
the T output steps; a TransformerDecoder and a linear layer to the 4 angles; padded frames are zeroed. The
class table grows (new rows appended, old rows kept).
"""

from __future__ import annotations

import math

import torch
from torch import nn

from vae.config import ModelConfig
from vae.errors import VaeError
from vae.layers import Stack

PHASE_COARSE, PHASE_STEP = 2.0, 0.5  # frames between the coarse, then the fine phase shifts `SequenceVAE.align` tries
# Weight of the earlier phase shifts per presented batch (about the last 5 demos count): the template's phase
# drifts while it trains, so early shifts go stale (measured in vae/README.md).
PHASE_DECAY = 0.8
# SD (frames) of the Gaussian prior on a demo's shift around its class's mean shift (the alignment is the posterior
# mode): keeps an early, poor template of a new class from sending its next demo to the edge of the range.
PHASE_PRIOR_SD = 3.0


def sinusoidal_encoding(positions: torch.Tensor, d_model: int) -> torch.Tensor:
    """Sinusoidal encoding of Vaswani et al. of (possibly fractional) positions (...,) -> (..., d_model)."""
    div = torch.exp(torch.arange(0, d_model, 2, dtype=torch.float32) * (-math.log(10000.0) / d_model))
    angle = positions[..., None].to(torch.float32) * div
    pe = torch.stack([torch.sin(angle), torch.cos(angle)], dim=-1).flatten(-2)
    return pe[..., :d_model]


def centred(a: torch.Tensor, valid: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(..., T, F) values minus their mean over the ``valid`` (..., T, 1) frames (zero elsewhere), and that mean
    (..., 1, F)."""
    mean = (a * valid).sum(-2, keepdim=True) / valid.sum(-2, keepdim=True).clamp_min(1.0)
    return (a - mean) * valid, mean


def misfit(template: torch.Tensor, x: torch.Tensor, scale: torch.Tensor, valid: torch.Tensor,
           affine: bool) -> torch.Tensor:
    """Half the squared error (..., C) of candidate templates (..., C, T, F) against sequences (..., 1, T, F), both
    divided by ``scale`` (..., 1, 1, F), over the ``valid`` (..., 1, T, 1) frames, summed over frames and channels.
    ``affine``: each channel of a template is first fitted to the sequence by least squares with its own offset and a
    non-negative gain, so a sequence that differs from the template only in amplitude or offset fits every shift
    alike and only its timing picks one."""
    if not affine:
        return 0.5 * (((template - x) / scale).square() * valid).sum((-2, -1))
    template, x, valid = template / scale, x / scale, valid.to(template.dtype)
    t, d = centred(template, valid)[0], centred(x, valid)[0]
    explained = (t * d).sum(-2).clamp_min(0.0).square() / t.square().sum(-2).clamp_min(1e-12)
    return 0.5 * (d.square().sum(-2) - explained).sum(-1)


class SequenceVAE(nn.Module):
    """Conditional VAE; ``forward`` takes a batch dict ``{x, y, mask, lengths}`` (y = class-table rows)."""

    def __init__(self, cfg: ModelConfig, n_classes: int = 0) -> None:
        super().__init__()
        self.cfg = cfg
        d = cfg.d_model
        self.register_buffer("pe", sinusoidal_encoding(torch.arange(cfg.max_len), d), persistent=False)
        self.embed = nn.Linear(cfg.n_features, d)
        block = {"d_model": d, "heads": cfg.heads, "ff_size": cfg.ff_size, "dropout": cfg.dropout,
                 "activation": cfg.activation, "norm_first": cfg.norm_first}
        self.encoder = Stack(cfg.layers, cross=False, **block)
        self.dist_tokens = nn.Parameter(torch.randn(2, d) * 0.02)
        self.to_mu = nn.Linear(d, cfg.latent_dim)
        self.to_logvar = nn.Linear(d, cfg.latent_dim)
        self.from_z = nn.Linear(cfg.latent_dim, d)
        self.decoder = Stack(cfg.layers, cross=True, self_attention=cfg.decoder_self_attention, **block)
        self.out = nn.Linear(d, cfg.n_features)
        if cfg.class_statistics:
            nn.init.zeros_(self.out.weight)
            nn.init.zeros_(self.out.bias)
        if cfg.centered_output:
            # The mean pose of a sample: class mean + scale * offset(z); the decoder's pattern is centred.
            self.z_offset = nn.Linear(cfg.latent_dim, cfg.n_features)
            nn.init.zeros_(self.z_offset.weight)
            nn.init.zeros_(self.z_offset.bias)
        # Per-class running mean pose and per-angle scale of the demonstrations seen (set by the strategy).
        self.register_buffer("stat_mean", torch.zeros(0, cfg.n_features))
        self.register_buffer("stat_scale", torch.ones(0, cfg.n_features))
        # Per-class decayed count, sum and sum of squares of the inferred phase shifts of the demonstrations seen.
        self.register_buffer("phase_moments", torch.zeros(0, 3))
        if cfg.pose_spread > 0:  # per class and angle: count, sum and sum of squares of the demos' mean poses
            self.register_buffer("pose_moments", torch.zeros(0, 3, cfg.n_angles))
        # Mean and scale over all demonstrations seen (any class): standardise the encoder's input.
        self.register_buffer("input_mean", torch.zeros(cfg.n_features))
        self.register_buffer("input_scale", torch.ones(cfg.n_features))
        # Per-angle log-scale of the gaussian reconstruction likelihood (used only by recon="gaussian").
        self.log_sigma = nn.Parameter(torch.zeros(cfg.n_features))
        self.class_bias = nn.ParameterList()
        for _ in range(n_classes):
            self.add_class()
        # (mask, y, k, constants) of the last batch `forward` saw: the repetitions of a presented batch reuse them.
        self._batch_cache: tuple | None = None

    @property
    def n_classes(self) -> int:
        """Rows of the class table."""
        return len(self.class_bias)

    def add_class(self) -> None:
        """Append a class row (old rows are kept): its statistics and its class bias (`class_bias`)."""
        f = self.cfg.n_features
        self.stat_mean = torch.cat([self.stat_mean, torch.zeros(1, f)])
        self.stat_scale = torch.cat([self.stat_scale, torch.ones(1, f)])
        self.phase_moments = torch.cat([self.phase_moments, torch.zeros(1, 3)])
        if self.cfg.pose_spread > 0:
            self.pose_moments = torch.cat([self.pose_moments, torch.zeros(1, 3, self.cfg.n_angles)])
        self.class_bias.append(nn.Parameter(torch.randn(self.cfg.d_model) * self.cfg.class_bias_init))

    def set_statistics(self, row: int, mean: torch.Tensor, scale: torch.Tensor, pooled_mean: torch.Tensor,
                       pooled_scale: torch.Tensor) -> None:
        """Set class ``row``'s mean pose and per-angle scale and the pooled ones of all classes seen."""
        self.stat_mean[row] = mean
        self.stat_scale[row] = scale
        self.input_mean.copy_(pooled_mean)
        self.input_scale.copy_(pooled_scale)

    def record_phase(self, row: int, shifts: torch.Tensor) -> None:
        """Add the inferred phase shifts of demonstrations of class ``row`` to its moments, the older ones decayed
        by PHASE_DECAY per call: the template's phase drifts while it trains, so early shifts go stale."""
        s = shifts.to(torch.float32)
        m = self.phase_moments[row]
        m.mul_(PHASE_DECAY).add_(torch.stack([s.new_tensor(float(len(s))), s.sum(), s.square().sum()]))

    def mean_poses(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """(B, angles) mean angles of the sequences x (B, T, F) over their valid frames."""
        return centred(x[..., :self.cfg.n_angles], mask[..., None].to(x.dtype))[1].squeeze(-2)

    def record_pose(self, row: int, x: torch.Tensor, mask: torch.Tensor) -> None:
        """Add the mean poses (`mean_poses`) of demonstrations x (B, T, F) of class ``row`` to the class's moments
        (count, sum, sum of squares)."""
        poses = self.mean_poses(x, mask).to(torch.float32)
        self.pose_moments[row].add_(torch.stack([torch.full_like(poses[0], float(len(poses))), poses.sum(0),
                                                 poses.square().sum(0)]))

    def vary_pose(self, x: torch.Tensor, row: int, mask: torch.Tensor, spread: float, reference: torch.Tensor,
                  reference_mask: torch.Tensor) -> torch.Tensor:
        """Samples x (N, T, F) of class ``row`` with each angle moved by an offset from N(0, s^2): s^2 = the variance
        of the class's demonstrations' mean poses (`record_pose`) times ``spread``^2, less the variance of the mean
        poses of the ``reference`` samples (the decoder's own; 0 where that is already larger) (global RNG)."""
        n, moments = self.cfg.n_angles, self.pose_moments[row]
        count = moments[0].clamp_min(1e-12)
        person = (moments[2] / count - (moments[1] / count).square()).clamp_min(0.0) * spread**2
        own = self.mean_poses(reference, reference_mask).var(0, unbiased=False)
        out = x.clone()
        offset = (person - own).clamp_min(0.0).sqrt() * torch.randn(len(x), 1, n)
        out[..., :n] = (x[..., :n] + offset) * mask[..., None].to(x.dtype)
        return out

    def phase_distribution(self, row: int) -> tuple[float, float]:
        """Mean and SD (frames) of class ``row``'s inferred phase shifts (0, 0 before any)."""
        n, total, squares = self.phase_moments[row].tolist()
        if n == 0:
            return 0.0, 0.0
        mean = total / n
        return mean, max(squares / n - mean * mean, 0.0) ** 0.5

    def align(self, x: torch.Tensor, y: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """(B,) phase shift of each sequence: the one whose decoded template (z = 0) fits it best (standardised squared
        error, with ``phase_fit`` "affine" after each angle's own offset and gain fit (`misfit`), plus the
        PHASE_PRIOR_SD prior), within +- ``phase_frames`` of its class's mean shift so far; coarse
        shifts PHASE_COARSE apart, then PHASE_STEP steps around the best (ties go to the smaller change). A class's
        first sequence has no template of its own yet: it gets 0, which anchors the class's phase."""
        seen = self.phase_moments[y, 0] > 0
        centre = torch.where(seen, self.phase_moments[y, 1] / self.phase_moments[y, 0].clamp_min(1e-12), 0.0)
        centre = (centre / PHASE_STEP).round() * PHASE_STEP
        half = int(self.cfg.phase_frames / PHASE_COARSE)
        coarse = torch.tensor(sorted((i * PHASE_COARSE for i in range(-half, half + 1)), key=abs))
        best = self._best_shift(x, y, mask, centre[:, None] + coarse[None], centre)
        steps = torch.arange(-PHASE_COARSE / 2, PHASE_COARSE / 2 + PHASE_STEP / 2, PHASE_STEP)
        best = self._best_shift(x, y, mask, best[:, None] + steps[torch.argsort(steps.abs(), stable=True)][None],
                                centre)
        return torch.where(seen, best, 0.0)

    def _best_shift(self, x: torch.Tensor, y: torch.Tensor, mask: torch.Tensor, grid: torch.Tensor,
                    centre: torch.Tensor) -> torch.Tensor:
        """(B,) the shift of ``grid`` (B, C) (candidates per sequence) whose template fits each sequence best, under
        the prior around ``centre`` (B,)."""
        b, c = grid.shape
        with torch.no_grad():
            z = torch.zeros(b * c, self.cfg.latent_dim)
            out = self.decode(z, y.repeat_interleave(c), mask.repeat_interleave(c, 0), shift=grid.reshape(-1))
            n = self.cfg.n_angles  # the flags do not move the phase
            scale = self.scale_of(y)[:, None, None, :n]
            err = misfit(out.reshape(b, c, *x.shape[1:])[..., :n], x[:, None, :, :n], scale, mask[:, None, :, None],
                         self.cfg.phase_fit == "affine")
            err = err + (grid - centre[:, None]).square() / (2 * PHASE_PRIOR_SD**2)
        return grid[torch.arange(b), err.argmin(1)]

    def scale_of(self, y: torch.Tensor) -> torch.Tensor:
        """(B, F) per-angle scales of the classes y (ones unless ``class_statistics``)."""
        return self.stat_scale[y] if self.cfg.class_statistics else torch.ones(len(y), self.cfg.n_features)

    def _class_rows(self, y: torch.Tensor) -> torch.Tensor:
        """(B, d_model) class biases of the rows y."""
        if int(y.max()) >= self.n_classes or int(y.min()) < 0:
            raise VaeError(f"class index {y.tolist()} outside the class table of {self.n_classes} rows")
        return torch.stack(list(self.class_bias))[y]

    def positional(self, mask: torch.Tensor, shift: torch.Tensor | None = None) -> torch.Tensor:
        """(B, T, d_model) encodings of the frames: absolute frame index, or index rescaled to the length.

        ``shift`` (B, 1), if given, is added to every frame's position (in frames).
        """
        t = mask.shape[1]
        if self.cfg.time_encoding == "absolute" and shift is None:
            return self.pe[:t].expand(mask.shape[0], -1, -1)
        positions = torch.arange(t, dtype=torch.float32)[None, :].expand(mask.shape[0], -1)
        if self.cfg.time_encoding == "relative":
            lengths = mask.sum(1, keepdim=True).clamp_min(1).to(torch.float32)
            positions = positions * (self.cfg.reference_frames / lengths)
        if shift is not None:
            positions = positions + shift
        return sinusoidal_encoding(positions, self.cfg.d_model)

    def encode(self, x: torch.Tensor, mask: torch.Tensor,
               pe: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Posterior mean and log-variance (B, latent) of the sequences x (B, T, F) with valid-frame mask.

        ``pe``: the frames' `positional` encodings, if already computed.
        """
        if self.cfg.class_statistics:
            x = (x - self.input_mean) / self.input_scale * mask[..., None].to(x.dtype)
        h = self.embed(x) + (self.positional(mask) if pe is None else pe)
        tokens = self.dist_tokens.expand(x.shape[0], -1, -1)
        h = torch.cat([tokens, h], dim=1)
        pad = torch.cat([mask.new_ones(x.shape[0], 2), mask], dim=1)
        h = self.encoder(h, pad)
        return self.to_mu(h[:, 0]), self.to_logvar(h[:, 1])

    def decode(self, z: torch.Tensor, y: torch.Tensor, mask: torch.Tensor,
               pe: torch.Tensor | None = None, shift: torch.Tensor | None = None) -> torch.Tensor:
        """Sequences (B, T, F) for latents z (B, latent) and classes y; frames where ~mask are zero.

        ``pe``: the frames' unshifted `positional` encodings, if already computed (unused with a shift).
        ``shift`` (B,): phase shifts (frames) added to the frame positions (`ModelConfig.phase_frames`).
        """
        memory = (self.from_z(z) + self._class_rows(y))[:, None]
        if shift is not None:
            queries = self.positional(mask, shift[:, None])
        else:
            queries = self.positional(mask) if pe is None else pe
        h = self.decoder(queries, mask, memory)
        out = self.out(h)
        if self.cfg.centered_output:
            w = mask[..., None].to(h.dtype)
            centre = (out * w).sum(1, keepdim=True) / w.sum(1, keepdim=True).clamp_min(1.0)
            out = out - centre + self.z_offset(z)[:, None]
        if self.cfg.class_statistics:
            out = out * self.stat_scale[y][:, None] + self.stat_mean[y][:, None]
        return out * mask[..., None].to(h.dtype)

    def forward(self, batch: dict[str, torch.Tensor], k_samples: int = 1,
                generator: torch.Generator | None = None) -> dict[str, torch.Tensor]:
        """Encode, draw K posterior samples per input (reparameterised), decode; returns mu, logvar, recon.

        ``recon`` has shape (K, B, T, F). A batch's ``shift`` (B,), if present, is its sequences' phase shifts.
        """
        pe, y, mask, pe_k = self._constants(batch, k_samples)
        mu, logvar = self.encode(batch["x"], batch["mask"], pe)
        b = mu.shape[0]
        eps = torch.randn((k_samples, *mu.shape), generator=generator, dtype=mu.dtype)
        z = (mu + eps * torch.exp(0.5 * logvar)).reshape(k_samples * b, -1)
        shift = batch["shift"].repeat(k_samples) if "shift" in batch else None
        recon = self.decode(z, y, mask, pe_k, shift).reshape(k_samples, b, *batch["x"].shape[1:])
        return {"mu": mu, "logvar": logvar, "recon": recon}

    def _constants(self, batch: dict[str, torch.Tensor], k: int) -> tuple[torch.Tensor, ...]:
        """Encoder encodings, K-repeated classes, mask and encodings of a batch; cached while the same batch
        tensors come back (a presented batch's N repetitions), so they are computed once per batch."""
        mask, y = batch["mask"], batch["y"]
        cache = self._batch_cache
        if cache is None or cache[0] is not mask or cache[1] is not y or cache[2] != k:
            pe = self.positional(mask)
            cache = (mask, y, k, (pe, y.repeat(k), mask.repeat(k, 1), pe.repeat(k, 1, 1)))
            self._batch_cache = cache
        return cache[3]
