"""Configuration dataclasses of the learner, validated on construction.

Defaults are the paper's final choice (1 layer, 4 heads, Adam, batch size 1, latent 12 class-specific /
16 multi-class, 10 repetitions multi-class) except where a note says otherwise. The values the paper does
not give (lr, beta, K, ff size, d_model, dropout, pooling, reconstruction loss) were chosen by seeded
measurement on the ICDL 2022 data; each choice is noted at its default.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

POOLINGS = ("tokens", "mean")
TIME_ENCODINGS = ("absolute", "relative")
OPTIMIZERS = ("adam", "sgd", "adabelief")
RECON_LOSSES = ("l1", "mse", "gaussian")
STRATEGIES = ("class-specific", "naive", "replay-continuous", "replay-after")
# Latent (and phase) spread of the samples: 1 = the fitted distributions. On the real data 1.25 keeps the medium
# robustness (diversity 0.61 -> 0.72 class-specific) but in the default teaching run wave then misses its target
# in 2 of 5 seeds, so 1.0 is the best trade-off measured (README, learner section).
DEFAULT_TEMPERATURE = 1.0


class ConfigError(ValueError):
    """A configuration field has an invalid value; the message names the field and the value."""


def _check(ok: bool, cls: str, name: str, value: Any, rule: str) -> None:
    if not ok:
        raise ConfigError(f"{cls}.{name}: {value!r} is invalid ({rule})")


# Upper bounds of the integer sizes: far above any useful setting, low enough that a typo cannot exhaust memory.
SIZE_LIMITS = {"d_model": 2048, "ff_size": 8192, "layers": 32, "heads": 64, "latent_dim": 1024, "memory_tokens": 256,
               "n_features": 64, "max_len": 1000, "batch_size": 4096, "k_samples": 100_000, "threads": 1024,
               "repetitions": 10_000, "candidates_per_sample": 1000, "retrain_repetitions": 10_000}


def _positive_int(obj: Any, *names: str) -> None:
    for name in names:
        v = getattr(obj, name)
        high = SIZE_LIMITS.get(name, 1_000_000)
        ok = isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= high
        _check(ok, type(obj).__name__, name, v, f"must be an integer in 1..{high}")


def _finite(obj: Any, name: str, low: float, high: float, *, low_open: bool = False) -> None:
    v = getattr(obj, name)
    ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
    ok = ok and (v > low if low_open else v >= low) and v <= high
    bracket = "(" if low_open else "["
    _check(ok, type(obj).__name__, name, v, f"must be a finite number in {bracket}{low}, {high}]")


class _Serializable:
    """`to_dict` / `from_dict` shared by the config dataclasses (unknown keys are an error)."""

    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-ready dict."""
        return asdict(self)  # type: ignore[call-overload]

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "<dict>") -> Any:
        """Build from a dict; an unknown key raises ConfigError naming the source and key."""
        if not isinstance(data, dict):
            raise ConfigError(f"{source}: {cls.__name__} must be a mapping, got {type(data).__name__}")
        known = {f.name for f in fields(cls)}  # type: ignore[arg-type]
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"{source}: unknown field {cls.__name__}.{unknown[0]} (known: {sorted(known)})")
        try:
            return cls(**data)
        except ConfigError as exc:
            raise ConfigError(f"{source}: {exc}") from None


@dataclass(frozen=True)
class ModelConfig(_Serializable):
    """Architecture of the ACTOR-style conditional transformer VAE."""

    # Angles per frame (the dataset's 4 planar columns).
    n_features: int = 4
    # Latent size; None resolves to the paper's 12 (class-specific) or 16 (multi-class) in make_strategy.
    latent_dim: int | None = None
    # Transformer width (not given in the paper). Measured: 64 (128 with ff 256 no better online, slower).
    d_model: int = 64
    # Feed-forward width. Measured: 128 (the paper code 2048 is slower: see benchmarks/bench_train.py).
    ff_size: int = 128
    # Tokens the decoder's memory holds, each its own projection of z plus the class bias (ACTOR: 1).
    memory_tokens: int = 1
    # Transformer layers in the encoder and in the decoder (paper: 1).
    layers: int = 1
    # Attention heads (paper: 4); must divide d_model.
    heads: int = 4
    # Dropout in the transformer layers. Deviation: 0.0 (ACTOR 0.1); with 5 updates per demo it only slows learning.
    dropout: float = 0.0
    # Activation of the feed-forward layers (ACTOR: gelu).
    activation: str = "gelu"
    # Posterior pooling: "tokens" (ACTOR's mu/sigma query tokens) or "mean" (the paper's code: masked mean).
    pooling: str = "tokens"
    # Also feed the class to the encoder (a learned class bias added to its input); the paper does not.
    encoder_conditioned: bool = False
    # Longest sequence the positional encoding covers (frames).
    max_len: int = 1000
    # Pre-layer-norm transformer layers. Deviation: True (ACTOR/torch post-norm learns slower online, measured).
    norm_first: bool = True
    # Positional encoding of frame t: "absolute" (t, ACTOR) or "relative" (t * reference_frames / length).
    # Deviation: relative - demos differ in speed; stretched to one length their periods line up (measured better).
    time_encoding: str = "relative"
    # Length the relative encoding stretches every sequence to (about the dataset's 27-33 frames).
    reference_frames: float = 30.0
    # Decoder output = class mean pose + class per-angle scale * linear output (running statistics of the
    # demos seen, zero-initialised output layer; encoder input standardised by the pooled statistics).
    # Deviation from the paper/ACTOR: True - without it the narrow mean intervals of still joints are missed.
    class_statistics: bool = True
    # Centre the decoded pattern over each sample's valid frames and add a learned linear offset of z, so a
    # sample's mean pose is the class mean (+ what z encodes). Needs class_statistics.
    # Deviation: True - online, the decoded mean pose drifted out of the narrow intervals (measured).
    centered_output: bool = True
    # Inferred phase: each presented demo is aligned to the class's current decoded template by the time shift
    # (within +- this many reference frames, `SequenceVAE.align`) that fits it best; the decoder is trained with
    # that shift added to its frame positions, and samples draw their shift from a Gaussian fitted on the shifts
    # of the demos seen (per class, ex-post density estimation on the phase). 0 = off.
    # Deviation (not in ACTOR/the paper): 10 - without it z is ignored and the samples are one template per class
    # (class-specific, seeds 0-4, S20 diversity dance/fly/wave 0.08/0.07/0.07 off, 0.63/0.61/0.61 on, medium
    # 1.0/1.0/0.99 either way). 0 (with decoder_self_attention) is the paper's model (benchmarks/bench_train.py).
    phase_frames: float = 10.0
    # Self-attention among the decoder's frames (ACTOR: yes). Deviation: False - each frame is then decoded from its
    # own position and z alone, so a phase shift moves the motion without changing its amplitude. Measured with the
    # inferred phase, seeds 0-4, wave medium robustness mean | worst: class-specific 0.99 | 0.98 vs 0.96 | 0.94 with
    # it, replay-continuous 0.93 | 0.83 vs 0.85 | 0.59.
    decoder_self_attention: bool = False
    # SD of the random initial class bias (0 = zeros). Deviation: 1.0 - zero-initialised rows grow too slowly to
    # separate the classes of a multi-class VAE, whose samples then average two classes' patterns (replay-continuous
    # seed 0, dance after 20 fly demos: 0.08 with zeros, 0.98 with 1.0).
    class_bias_init: float = 1.0
    # Floor of the per-angle scale (normalised units; 0.02 = 3.6 degrees) so still joints keep a usable scale.
    min_scale: float = 0.02

    def __post_init__(self) -> None:
        _positive_int(self, "memory_tokens", "n_features", "d_model", "ff_size", "layers", "heads", "max_len")
        if self.latent_dim is not None:
            _positive_int(self, "latent_dim")
        _check(self.d_model % self.heads == 0, "ModelConfig", "heads", self.heads,
               f"must divide d_model={self.d_model}")
        _finite(self, "dropout", 0.0, 0.9)
        _check(self.activation in ("gelu", "relu"), "ModelConfig", "activation", self.activation,
               "must be 'gelu' or 'relu'")
        _check(self.pooling in POOLINGS, "ModelConfig", "pooling", self.pooling, f"must be one of {POOLINGS}")
        _finite(self, "min_scale", 0.0, 10.0, low_open=True)
        _finite(self, "class_bias_init", 0.0, 100.0)
        _finite(self, "phase_frames", 0.0, 1000.0)
        _check(self.class_statistics or not self.centered_output, "ModelConfig", "centered_output",
               self.centered_output, "needs class_statistics")
        for name in ("encoder_conditioned", "norm_first", "class_statistics", "centered_output",
                     "decoder_self_attention"):
            _check(isinstance(getattr(self, name), bool), "ModelConfig", name, getattr(self, name),
                   "must be true or false")
        _check(self.time_encoding in TIME_ENCODINGS, "ModelConfig", "time_encoding", self.time_encoding,
               f"must be one of {TIME_ENCODINGS}")
        _finite(self, "reference_frames", 1.0, 1000.0)


@dataclass(frozen=True)
class TrainConfig(_Serializable):
    """The online optimisation: what one presented batch of demonstrations does to the weights."""

    # Optimiser: adam (paper), sgd or adabelief (pytorch_optimizer.AdaBelief).
    optimizer: str = "adam"
    # Learning rate. Measured: 1e-3 (the paper's code 1e-4 learns almost nothing in 100 online updates).
    lr: float = 1e-3
    # Learning-rate multiplier of the decoder's output layer (zero-initialised with class_statistics, it must
    # grow to O(1) weights within a few updates). None resolves to 10 (class-specific) or 3 (multi-class) in
    # make_strategy. Measured (medium, mean | worst of seeds 0-4, without ema_decay): class-specific wave S10
    # with 10: 0.97 | 0.93, with 6: 0.94 | 0.84, with 3: 0.83 | 0.68 (S20 1.0 / 1.0 / 0.96); replay-continuous
    # final dance with 3: 0.96, with 6: 0.95, with 10: 0.88 (forgetting 0.12). Earlier: 1, 3, 10, 30, 50, 150 tried.
    output_lr_scale: float | None = None
    # Learning-rate decay over a class's demonstrations: lr / (1 + k / lr_decay_demos) for the k-th (from 0)
    # demo of the class, so later demos refine an average instead of replacing it. 0 = constant lr. None resolves
    # to 1 (class-specific) or 2 (multi-class) in make_strategy. Deviation (not in the paper): with a constant lr
    # the last demo dominates. Measured (medium, mean of seeds 0-4, without ema_decay): class-specific S15/S20
    # with 1: dance 1.0/1.0, fly 1.0/1.0, wave 1.0/0.96 vs with 2: 0.92/1.0, 0.85/0.90, 0.86/0.98; replay-continuous
    # final with 2: 0.96/0.99/0.99 (forgetting 0.04/0.01/0.01) vs with 1: 1.0/1.0/0.93 (forgetting 0/0/0.07), with 5:
    # 1.0/0.80/0.84.
    lr_decay_demos: float | None = None
    # Decay of an exponential moving average of the weights (Polyak averaging), which samples, reconstructs and
    # becomes the replay snapshot; 0 = use the trained weights themselves. Deviation (not in the paper): 0.9 -
    # one demo's updates swing every sample's oscillation SD across an interval edge (robustness 1.0 -> 0.0 from
    # one demo to the next). Measured (medium, mean | worst of seeds 0-4) with 0.9 vs 0: class-specific S10
    # wave 1.0 | 0.99 vs 0.97 | 0.93; replay-continuous final 1.0/1.0/0.99 vs 0.96/0.99/0.99, forgetting
    # 0/0/0.01 vs 0.04/0.01/0.01; 0.97 learns too slowly (S5 dance 0.0).
    ema_decay: float = 0.9
    # L2 weight decay of the optimiser.
    weight_decay: float = 0.0
    # Adam / AdaBelief moment decays; None: (0.0, 0.9) for adam, AdaBelief's own (0.9, 0.999) for adabelief
    # (beta1 = 0 makes its belief term vanish). Deviation for adam: momentum 0.9 spans two demos and averages
    # their phases away; (0.0, 0.9) measured better than (0.9, 0.999) and (0.5, 0.9).
    betas: tuple[float, float] | None = None
    # SGD momentum (ignored by adam / adabelief).
    momentum: float = 0.9
    # Demonstrations presented together (paper: 1).
    batch_size: int = 1
    # Updates on each presented batch; None resolves to 10 for every strategy. Deviation: the paper uses 5 for
    # class-specific VAEs (it found 5 <= N <= 10 best); 10 measured better here (S10 dance 0.99 -> 1.0, wave
    # 0.65 -> 0.86, 3 seeds).
    repetitions: int | None = None
    # KL weight beta of the ELBO (rc is a per-frame standardised mean). Measured: 1e-2 (1e-5..1e-1 tried);
    # smaller values leave prior samples off the posterior (their SD overshoots).
    beta: float = 1e-2
    # Posterior samples K per input in the reconstruction term (the paper's code: 10). Measured: 2
    # (class-specific mean robustness over S5..S20, 5 seeds: K=1 0.90, 2 0.94, 4 0.92-0.95; K=2 costs ~20 %).
    k_samples: int = 2
    # Reconstruction term over valid frames: l1 (the paper's code), mse (ACTOR) or gaussian (learned scale).
    recon: str = "mse"
    # Free bits: nats per latent dimension below which the KL is not penalised (0 = the plain ELBO).
    free_bits: float = 0.0
    # Weight of the moment-matching term (per-joint mean and SD of reconstruction vs input) added to rc.
    # Deviation (beyond the paper): 2.0 - keeps the oscillation amplitude that phase averaging shrinks
    # (0, 1, 2, 3, 5 tried).
    feature_weight: float = 2.0
    # Reconstruction error divided by the class's per-angle scale (needs class_statistics): every joint counts.
    # Deviation: True - still joints have tiny errors in degrees but narrow intervals.
    standardized_loss: bool = True
    # Gradient-norm clip (0 = off).
    grad_clip: float = 1.0
    # torch intra-op threads set by the trainer: 1 makes CPU runs reproducible and is fastest for batch 1.
    threads: int = 1

    def __post_init__(self) -> None:
        _check(self.optimizer in OPTIMIZERS, "TrainConfig", "optimizer", self.optimizer,
               f"must be one of {OPTIMIZERS}")
        _finite(self, "lr", 0.0, 10.0, low_open=True)
        _finite(self, "weight_decay", 0.0, 1.0)
        _finite(self, "ema_decay", 0.0, 0.9999)
        if self.output_lr_scale is not None:
            _finite(self, "output_lr_scale", 0.0, 1e4, low_open=True)
        if self.lr_decay_demos is not None:
            _finite(self, "lr_decay_demos", 0.0, 1e6)
        _finite(self, "momentum", 0.0, 0.999)
        betas = self.betas
        if betas is not None:
            ok = isinstance(betas, tuple | list) and len(betas) == 2 and all(
                isinstance(b, int | float) and not isinstance(b, bool) and 0.0 <= b < 1.0 for b in betas)
            _check(ok, "TrainConfig", "betas", betas, "must be two numbers in [0, 1)")
            object.__setattr__(self, "betas", tuple(float(b) for b in betas))
        _positive_int(self, "batch_size", "k_samples", "threads")
        if self.repetitions is not None:
            _positive_int(self, "repetitions")
        _finite(self, "beta", 0.0, 1e3)
        _finite(self, "free_bits", 0.0, 100.0)
        _finite(self, "feature_weight", 0.0, 1e3)
        _check(self.recon in RECON_LOSSES, "TrainConfig", "recon", self.recon, f"must be one of {RECON_LOSSES}")
        _finite(self, "grad_clip", 0.0, 1e6)
        _check(isinstance(self.standardized_loss, bool), "TrainConfig", "standardized_loss", self.standardized_loss,
               "must be true or false")


@dataclass(frozen=True)
class StrategyConfig(_Serializable):
    """Generative-replay settings of the incremental strategies (unused by class-specific and naive)."""

    # Replayed samples per old class for each new demonstration in an update's batch.
    replay_ratio: float = 1.0
    # Candidates drawn from the snapshot per replayed sample wanted; the accept filter keeps the valid ones.
    candidates_per_sample: int = 4
    # Level of the intervals the injected accept filter applies (the paper: medium).
    accept_level: str = "medium"
    # Updates per stored demonstration in the replay-after retraining (None: the training repetitions).
    retrain_repetitions: int | None = None

    def __post_init__(self) -> None:
        _finite(self, "replay_ratio", 0.0, 100.0)
        _positive_int(self, "candidates_per_sample")
        _check(self.accept_level in ("difficult", "medium", "easy"), "StrategyConfig", "accept_level",
               self.accept_level, "must be difficult, medium or easy")
        if self.retrain_repetitions is not None:
            _positive_int(self, "retrain_repetitions")
