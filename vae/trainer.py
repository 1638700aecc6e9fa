"""Online trainer: N updates (the "repetitions") on each presented batch; never iterates a dataset.

Determinism: every random draw of the learner (reparameterisation noise, dropout, generated lengths)
comes from torch's CPU generator, whose state each trainer keeps to itself (`RngState`) and swaps in
only while it works, so evaluation or other code between updates cannot change a run, and a resumed run
continues the exact stream. The trainer sets ``torch.set_num_threads(cfg.threads)`` (default 1): with one
intra-op thread CPU results are bit-for-bit reproducible and batch-1 updates are fastest.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import torch
from torch import nn

from vae.config import TrainConfig
from vae.errors import VaeError
from vae.losses import elbo_loss
from vae.model import SequenceVAE


def loss_terms(model: SequenceVAE, out: dict[str, torch.Tensor], batch: dict[str, torch.Tensor],
               cfg: TrainConfig) -> dict[str, torch.Tensor]:
    """The configured ELBO terms of a forward pass (standardised by the class scales if configured)."""
    scale = model.scale_of(batch["y"]) if cfg.standardized_loss else None
    return elbo_loss(out, batch, beta=cfg.beta, kind=cfg.recon, log_sigma=model.log_sigma, scale=scale,
                     feature_weight=cfg.feature_weight, flags=model.cfg.flag_channels, flag_weight=cfg.flag_weight)


class RngState:
    """A private torch CPU random stream: ``with rng.active():`` runs code on it and keeps its new state."""

    def __init__(self, seed: int) -> None:
        gen = torch.Generator().manual_seed(int(seed))
        self.state = gen.get_state()

    @contextmanager
    def active(self) -> Iterator[None]:
        """Swap the stream into torch's global generator for the block, then restore the caller's."""
        outer = torch.get_rng_state()
        torch.set_rng_state(self.state)
        try:
            yield
        finally:
            self.state = torch.get_rng_state()
            torch.set_rng_state(outer)


def make_optimizer(groups: list[dict], cfg: TrainConfig) -> torch.optim.Optimizer:
    """The configured optimiser over parameter groups (dicts with "params" and "name"; `OnlineTrainer` sets the
    learning rates)."""
    if cfg.optimizer == "adam":
        # fused: one kernel for all parameters instead of a loop over the ~45 tensors (measured in vae/README.md)
        return torch.optim.Adam(groups, lr=cfg.lr, betas=cfg.betas, weight_decay=cfg.weight_decay, fused=True)
    if cfg.optimizer == "sgd":
        return torch.optim.SGD(groups, lr=cfg.lr, momentum=cfg.momentum, weight_decay=cfg.weight_decay, foreach=True)
    from pytorch_optimizer import AdaBelief  # here: the package pulls in much of torch (half a second to import)

    return AdaBelief(groups, lr=cfg.lr, betas=cfg.betas, weight_decay=cfg.weight_decay)


def flatten_parameters(module: nn.Module, with_grad: bool) -> tuple[torch.Tensor, torch.Tensor | None]:
    """Move every parameter of ``module`` (and, ``with_grad``, a zeroed gradient) into one contiguous buffer.

    The parameters become views of the returned flat weights (values kept), their ``.grad`` views of the flat
    gradient, which backward then accumulates into in place: clipping, zeroing and the moving average are one op
    each instead of one per tensor (~45 here).
    """
    params = list(module.parameters())
    flat = torch.cat([p.detach().reshape(-1) for p in params])
    grad = torch.zeros_like(flat) if with_grad else None
    offset = 0
    for p in params:
        n = p.numel()
        p.data = flat[offset:offset + n].view_as(p)
        if grad is not None:
            p.grad = grad[offset:offset + n].view_as(p)
        offset += n
    return flat, grad


class OnlineTrainer:
    """One model, its optimiser, its learning-rate schedule and its random stream; ``present`` makes N updates on
    one batch.

    Optimiser groups, by name: "body" (the shared weights), "output" (the output layer), then "class0", "class1",
    ... (the class rows); `learning_rate` gives each its rate. The config must be resolved (`vae.config.resolve`).
    With ``ema_decay`` > 0, ``average`` holds a moving average of the weights (and the model's statistics),
    updated after every step and restarted from the weights when a class row is added.
    """

    def __init__(self, model: SequenceVAE, cfg: TrainConfig, seed: int) -> None:
        torch.set_num_threads(cfg.threads)
        self.model = model
        self.cfg = cfg
        head = list(model.out.parameters())
        special = {id(p) for p in [*model.class_bias, *head]}
        body = [p for p in model.parameters() if id(p) not in special]
        groups = [{"name": "body", "params": body}, {"name": "output", "params": head}]
        groups += [self._class_group(i) for i in range(model.n_classes)]
        self.optimizer = make_optimizer(groups, cfg)
        self._schedule(0)
        self.rng = RngState(seed)
        self._track()

    def _track(self) -> None:
        """Flatten the weights and gradients (`flatten_parameters`) and (re)start the average."""
        self._flat, self._grad = flatten_parameters(self.model, with_grad=True)
        self.average = copy.deepcopy(self.model).requires_grad_(False) if self.cfg.ema_decay > 0 else None
        if self.average is not None:
            for p in self.average.parameters():
                p.grad = None
            self._average_flat, _ = flatten_parameters(self.average, with_grad=False)
            pairs = zip(self.average.named_buffers(), self.model.buffers(), strict=True)
            self._buffer_pairs = [(mine, theirs) for (name, mine), theirs in pairs if name != "pe"]  # pe is constant

    @property
    def sampler(self) -> SequenceVAE:
        """The weights that sample and reconstruct: the moving average if configured, else the model."""
        return self.model if self.average is None else self.average

    def _update_average(self) -> None:
        if self.average is None:
            return
        with torch.no_grad():
            self._average_flat.lerp_(self._flat, 1.0 - self.cfg.ema_decay)
            for mine, theirs in self._buffer_pairs:
                mine.copy_(theirs)

    def _class_group(self, row: int) -> dict:
        return {"name": f"class{row}", "params": [self.model.class_bias[row]]}

    def add_class(self) -> int:
        """Grow the class table by one row (trained from now on); returns the new row's index."""
        with self.rng.active():
            self.model.add_class()
        row = self.model.n_classes - 1
        self.optimizer.add_param_group(self._class_group(row))
        self._track()
        return row

    def learning_rate(self, group: str, demo: int) -> float:
        """The learning rate of parameter group ``group`` while a class's ``demo``-th (from 0) demonstration trains:
        lr (times output_lr_scale for "output") / (1 + demo / lr_decay_demos), constant when lr_decay_demos is 0."""
        decay = self.cfg.lr_decay_demos
        factor = 1.0 if decay == 0 else 1.0 / (1.0 + demo / decay)
        return self.cfg.lr * (self.cfg.output_lr_scale if group == "output" else 1.0) * factor

    def _schedule(self, demo: int) -> None:
        for group in self.optimizer.param_groups:
            group["lr"] = self.learning_rate(group["name"], demo)

    def load_optimizer(self, state: dict) -> None:
        """Restore a saved optimiser state dict; the groups keep their names (checkpoints may lack them)."""
        names = [group["name"] for group in self.optimizer.param_groups]
        self.optimizer.load_state_dict(state)
        for group, name in zip(self.optimizer.param_groups, names, strict=True):
            group["name"] = name

    def _update(self, batch: dict[str, torch.Tensor]) -> dict[str, float]:
        out = self.model(batch, self.cfg.k_samples)
        terms = loss_terms(self.model, out, batch, self.cfg)
        if not torch.isfinite(terms["total"]):
            rc, kl = terms["rc"].detach().item(), terms["kl"].detach().item()
            raise VaeError(f"non-finite loss (rc={rc}, kl={kl}): lower TrainConfig.lr={self.cfg.lr}")
        self._grad.zero_()
        terms["total"].backward()
        if self.cfg.grad_clip > 0:  # as nn.utils.clip_grad_norm_, over the flat gradient
            self._grad.mul_((self.cfg.grad_clip / (self._grad.norm() + 1e-6)).clamp(max=1.0))
        self.optimizer.step()
        self._update_average()
        return {k: float(v.detach()) for k, v in terms.items()}

    def present(self, build: Callable[[int], dict[str, torch.Tensor]], repetitions: int,
                demo: int = 0) -> dict[str, float]:
        """``repetitions`` updates, update r on the batch ``build(r)`` (built on this trainer's random stream), at
        the learning rates of a class's ``demo``-th (from 0) demonstration (`learning_rate`).

        Returns the mean over the updates of rc, kl and total.
        """
        self._schedule(demo)
        self.model.train()
        totals = {"rc": 0.0, "kl": 0.0, **dict.fromkeys(self.model.cfg.flag_channels, 0.0), "total": 0.0}
        with self.rng.active():
            for r in range(repetitions):
                for k, v in self._update(build(r)).items():
                    totals[k] += v
        return {k: v / repetitions for k, v in totals.items()}
