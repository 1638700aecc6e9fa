"""Configuration dataclasses of the learner, validated on construction (`validation`), and `resolve`.

Defaults are the paper's final choice (1 layer, 4 heads, Adam, batch size 1, latent 12 class-specific /
16 multi-class, 10 repetitions multi-class) except where a note says "Deviation". The values the paper does
not give (lr, beta, K, ff size, d_model, dropout, reconstruction loss) were chosen by seeded measurement on the
ICDL 2022 data; the measurements are in vae/README.md.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, ClassVar

from vae.errors import ConfigError
from validation import Rule, Validated, boolean, checked, choice, integer, number, numbers, optional

TIME_ENCODINGS = ("absolute", "relative")
OPTIMIZERS = ("adam", "sgd", "adabelief")
RECON_LOSSES = ("l1", "mse", "gaussian")
PHASE_FITS = ("template", "affine")  # how a demo's phase shift is fitted (`ModelConfig.phase_fit`)
PAPER_STRATEGIES = ("class-specific", "naive", "replay-continuous", "replay-after")
# Baselines to stand the paper's strategies against (not in the paper): stored-demonstration rehearsal, joint training.
BASELINES = ("exemplar-replay", "joint")
STRATEGIES = PAPER_STRATEGIES + BASELINES
# The memory budget of one learner: parameters per VAE (80 MB of float32; a run holds about five copies: weights,
# two optimiser moments, the moving average, the replay snapshot), and the floats of one forward pass of
# ``rows`` sequences, counted at ``max_len`` frames and the wider of d_model and ff_size per layer (4 GiB).
MAX_PARAMETERS = 20_000_000
MAX_FORWARD_FLOATS = 2**30

FLAG_NAME = Rule(lambda v: isinstance(v, tuple | list) and all(isinstance(n, str) and n.isidentifier() and n not in
                                                                 ("rc", "kl", "total") for n in v),
                 "must be a list of loss-term names (identifiers other than rc, kl, total)", tuple)
# Latent (and phase) spread of the samples: 1 = the fitted distributions. 1.0, not the more diverse 1.15 or 1.25:
# with them the default teaching run misses its wave target in some seeds (measured in vae/README.md).
DEFAULT_TEMPERATURE = 1.0
TEMPERATURE = number(0.0, 10.0)  # the range of a sampling temperature (0: the class template)


@dataclass(frozen=True)
class ModelConfig(Validated):
    """Architecture of the ACTOR-style conditional transformer VAE.

    The sizes' upper bounds are far above any useful setting, low enough that a typo cannot exhaust memory.
    """

    error = ConfigError
    retired: ClassVar[dict[str, Any]] = {"memory_tokens": 1, "pooling": "tokens", "encoder_conditioned": False}
    introduced: ClassVar[dict[str, Any]] = {"phase_spread": 1.0, "phase_fit": "template", "pose_spread": 0.0}

    # Channels per frame: the dataset's 4 planar columns, then the flag channels.
    n_features: int = checked(4, integer(1, 64))
    # The last len(flag_channels) channels are flags (0/1 per frame, e.g. the forearm's side and the hand open), each
    # named by the loss term it goes into (one term per distinct name, outside rc); () = the paper's angles only.
    flag_channels: tuple[str, ...] = checked((), FLAG_NAME)
    # Latent size; None: the strategy's (`resolve`).
    latent_dim: int | None = checked(None, optional(integer(1, 1024)))
    # Transformer width (not given in the paper; measured in vae/README.md).
    d_model: int = checked(64, integer(1, 2048))
    # Feed-forward width (the paper's code: 2048, slower and no better; measured in vae/README.md).
    ff_size: int = checked(128, integer(1, 8192))
    # Transformer layers in the encoder and in the decoder (paper: 1).
    layers: int = checked(1, integer(1, 32))
    # Attention heads (paper: 4); must divide d_model.
    heads: int = checked(4, integer(1, 64))
    # Dropout in the transformer layers. Deviation: 0.0 (ACTOR 0.1): with few updates per demo it only slows learning.
    dropout: float = checked(0.0, number(0.0, 0.9))
    # Activation of the feed-forward layers (ACTOR: gelu).
    activation: str = checked("gelu", choice("gelu", "relu"))
    # Longest sequence the positional encoding covers (frames).
    max_len: int = checked(1000, integer(1, 1000))
    # Pre-layer-norm transformer layers. Deviation: True (ACTOR/torch post-norm learns slower online).
    norm_first: bool = checked(True, boolean())
    # Positional encoding of frame t: "absolute" (t, ACTOR) or "relative" (t * reference_frames / length).
    # Deviation: relative - demos differ in speed; stretched to one length their periods line up.
    time_encoding: str = checked("relative", choice(*TIME_ENCODINGS))
    # Length the relative encoding stretches every sequence to (about the dataset's 27-33 frames).
    reference_frames: float = checked(30.0, number(1.0, 1000.0))
    # Decoder output = class mean pose + class per-angle scale * a zero-initialised linear output; encoder input
    # standardised by the pooled statistics. Deviation: True - else the narrow intervals of still joints are missed.
    class_statistics: bool = checked(True, boolean())
    # Centre the decoded pattern and add a linear offset of z, so a sample's mean pose is the class mean (+ what z
    # encodes); needs class_statistics. Deviation: True - online, the decoded mean pose drifted out of the intervals.
    centered_output: bool = checked(True, boolean())
    # Inferred phase: the time shift (+- this many reference frames, `SequenceVAE.align`) that fits each demo to its
    # class's template, with a per-class Gaussian on the shifts that samples draw from; 0 = off (the paper's model).
    # Deviation: 10 - without it z is ignored and the samples are one template per class (measured in vae/README.md).
    phase_frames: float = checked(10.0, number(0.0, 1000.0))
    # Phase SD of the samples relative to the class's fitted one. Deviation: 1.15 - the fitted SD (decayed moments
    # of shifts found while the template drifted) is 12-17 % below the final template's shifts of the demos
    # (measured in vae/README.md).
    phase_spread: float = checked(1.15, number(0.0, 10.0))
    # How `SequenceVAE.align` scores a demo's candidate shift: "template" (squared error against the class template)
    # or "affine" (each angle's template first fitted to the demo with its own offset and gain, so that amplitude and
    # offset are left to z and only timing picks the shift: on raise-and-hold classes the plain fit read amplitude
    # as timing and over-dispersed the samples; measured in vae/README.md). The synthetic demonstrator's runs use
    # "affine" (`experiments.run.session.FRONTAL_PHASE_FIT`); "template" keeps the paper path's numbers.
    phase_fit: str = checked("template", choice(*PHASE_FITS))
    # Pose spread (beyond the paper): the SD of the class's demonstrations' mean poses (per angle) times this is what
    # the samples' mean poses spread by: each sample's angles get one offset each, topping up the spread the decoder
    # already has (`SequenceVAE.vary_pose`); 0 = off (the paper path). Why: the online learner hardly uses z, so
    # without it the samples of a held pose vary in timing only (measured in vae/README.md).
    pose_spread: float = checked(0.0, number(0.0, 10.0))
    # Self-attention among the decoder's frames (ACTOR: yes). Deviation: False - each frame is decoded from its
    # position and z alone, so a phase shift moves the motion without changing its amplitude.
    decoder_self_attention: bool = checked(False, boolean())
    # SD of the random initial class bias (0 = zeros). Deviation: 1.0 - zero rows grow too slowly to separate the
    # classes of a multi-class VAE, whose samples then average two classes' patterns.
    class_bias_init: float = checked(1.0, number(0.0, 100.0))
    # Floor of the per-angle scale (normalised units; 0.02 = 3.6 degrees) so still joints keep a usable scale.
    min_scale: float = checked(0.02, number(0.0, 10.0, low_open=True))

    def check(self) -> None:
        self.require(self.d_model % self.heads == 0, "heads", f"must divide d_model={self.d_model}")
        self.require(self.class_statistics or not self.centered_output, "centered_output", "needs class_statistics")
        self.require(len(self.flag_channels) < self.n_features, "flag_channels",
                     f"needs fewer names than n_features={self.n_features}")
        self.require(self.parameters() <= MAX_PARAMETERS, "d_model", f"with ff_size={self.ff_size} and "
                     f"layers={self.layers} gives about {self.parameters():,} parameters, more than the "
                     f"{MAX_PARAMETERS:,} of the memory budget")

    @property
    def n_angles(self) -> int:
        """Channels before the flags: the angles rc, the features and the phase alignment use."""
        return self.n_features - len(self.flag_channels)

    def parameters(self) -> int:
        """About how many parameters one VAE of this config has (attention and feed-forward of the encoder's
        and the decoder's layers; the rest is small)."""
        return 2 * self.layers * (4 * self.d_model**2 + 2 * self.d_model * self.ff_size)

    def forward_floats(self, rows: int) -> int:
        """The floats one forward pass of ``rows`` sequences holds at most (`MAX_FORWARD_FLOATS`)."""
        return 2 * rows * self.layers * self.max_len * max(self.d_model, self.ff_size)


def check_budget(model: ModelConfig, rows: int, what: str) -> None:
    """ConfigError when ``rows`` sequences at once (``what``: the setting that asks for them) exceed the memory
    budget of ``model`` (`MAX_FORWARD_FLOATS`)."""
    if model.forward_floats(rows) > MAX_FORWARD_FLOATS:
        raise ConfigError(f"{what}: {rows:,} sequences at once with d_model={model.d_model}, ff_size="
                          f"{model.ff_size}, layers={model.layers}, max_len={model.max_len} exceed the memory budget "
                          f"({MAX_FORWARD_FLOATS:,} floats in one forward pass)")


@dataclass(frozen=True)
class TrainConfig(Validated):
    """The online optimisation: what one presented batch of demonstrations does to the weights."""

    error = ConfigError
    retired: ClassVar[dict[str, Any]] = {"free_bits": 0.0}
    # beta of runs started when every strategy resolved it to 0.01: a resumed run keeps its checkpoint's
    introduced: ClassVar[dict[str, Any]] = {"beta": 1e-2}

    # Optimiser: adam (paper), sgd or adabelief (pytorch_optimizer.AdaBelief).
    optimizer: str = checked("adam", choice(*OPTIMIZERS))
    # Learning rate (the paper's code: 1e-4, which learns almost nothing online; measured in vae/README.md).
    lr: float = checked(1e-3, number(0.0, 10.0, low_open=True))
    # Learning-rate multiplier of the decoder's output layer, zero-initialised with class_statistics, which must grow
    # to O(1) weights within a few updates. None: the strategy's (`resolve`).
    output_lr_scale: float | None = checked(None, optional(number(0.0, 1e4, low_open=True)))
    # Learning-rate decay over a class's demos: lr / (1 + k / lr_decay_demos) for its k-th (from 0); 0 = constant.
    # None: the strategy's (`resolve`). Deviation (not in the paper): with a constant lr the last demo dominates.
    lr_decay_demos: float | None = checked(None, optional(number(0.0, 1e6)))
    # Decay of an exponential moving average of the weights, which samples, reconstructs and becomes the replay
    # snapshot; 0 = the trained weights. Deviation: 0.9 - one demo's updates otherwise swing every sample's
    # oscillation across an interval edge (measured in vae/README.md).
    ema_decay: float = checked(0.9, number(0.0, 0.9999))
    # L2 weight decay of the optimiser.
    weight_decay: float = checked(0.0, number(0.0, 1.0))
    # Adam / AdaBelief moment decays; None: the optimiser's (`BETAS`).
    betas: tuple[float, float] | None = checked(None, optional(numbers(2, 0.0, 1.0, high_open=True)))
    # SGD momentum (ignored by adam / adabelief).
    momentum: float = checked(0.9, number(0.0, 0.999))
    # Demonstrations presented together (paper: 1).
    batch_size: int = checked(1, integer(1, 4096))
    # Updates on each presented batch; None: the strategy's (`resolve`).
    repetitions: int | None = checked(None, optional(integer(1, 10_000)))
    # KL weight beta of the ELBO (rc is a per-frame standardised mean; measured in vae/README.md). None: the
    # strategy's (`BETA`).
    beta: float | None = checked(None, optional(number(0.0, 1e3)))
    # Posterior samples K per input in the reconstruction term (the paper's code: 10; measured in vae/README.md).
    k_samples: int = checked(2, integer(1, 100_000))
    # Reconstruction term over valid frames: l1 (the paper's code), mse (ACTOR) or gaussian (learned scale).
    recon: str = checked("mse", choice(*RECON_LOSSES))
    # Weight of the moment-matching term (per-joint mean and SD of reconstruction vs input) added to rc.
    # Deviation (beyond the paper): 2.0 - keeps the oscillation amplitude that phase averaging shrinks.
    feature_weight: float = checked(2.0, number(0.0, 1e3))
    # Weight of each flag term (squared error of the 0/1 flag channels, ModelConfig.flag_channels) beside rc.
    flag_weight: float = checked(1.0, number(0.0, 1e3))
    # Reconstruction error divided by the class's per-angle scale (needs class_statistics): every joint counts.
    # Deviation: True - still joints have tiny errors in degrees but narrow intervals.
    standardized_loss: bool = checked(True, boolean())
    # Gradient-norm clip (0 = off).
    grad_clip: float = checked(1.0, number(0.0, 1e6))
    # torch intra-op threads set by the trainer: 1 makes CPU runs reproducible and is fastest for batch 1.
    threads: int = checked(1, integer(1, 1024))


@dataclass(frozen=True)
class StrategyConfig(Validated):
    """Replay settings of the incremental strategies (unused by class-specific and naive): generative replay, and
    the exemplar-replay baseline's memory."""

    error = ConfigError
    introduced: ClassVar[dict[str, Any]] = {"replay_weight": 1.0, "exemplars_per_class": 5, "replay_classes": None}

    # Replayed samples per old class for each new demonstration in an update's batch.
    replay_ratio: float = checked(1.0, number(0.0, 100.0))
    # Loss weight of each replayed sample relative to a presented demonstration (1 = an even mean over the batch).
    # Deviation: 0.5 - at 1 the replayed classes hold back the new one (measured in vae/README.md).
    replay_weight: float = checked(0.5, number(0.0, 100.0, low_open=True))
    # Most old classes one update replays, taken in rotation when more were learned (each still gets replay_ratio
    # samples), so an update costs the same at 12 classes as at replay_classes + 1; None: every old class (the
    # paper's). Deviation: 3 - measured in vae/README.md; with at most 3 old classes nothing changes.
    replay_classes: int | None = checked(3, optional(integer(1, 10_000)))
    # Candidates drawn from the snapshot per replayed sample wanted; the accept filter keeps the valid ones.
    candidates_per_sample: int = checked(4, integer(1, 1000))
    # Level of the intervals the injected accept filter applies (the paper: medium).
    accept_level: str = checked("medium", choice("difficult", "medium", "easy"))
    # Updates per stored demonstration in the replay-after retraining; None: the training repetitions.
    retrain_repetitions: int | None = checked(None, optional(integer(1, 10_000)))
    # exemplar-replay: demonstrations stored per class (the first ones shown), replayed in place of snapshot samples.
    exemplars_per_class: int = checked(5, integer(1, 10_000))


# The values of the fields left None, per kind of strategy: (class-specific, multi-class: every other strategy).
PER_STRATEGY: dict[str, dict[str, tuple[Any, Any]]] = {
    "model": {"latent_dim": (12, 16)},  # the paper's
    "train": {
        "repetitions": (10, 10),  # Deviation: the paper uses 5 class-specific; 10 measured better (vae/README.md)
        "lr_decay_demos": (1.0, 2.0),  # measured (vae/README.md)
        "output_lr_scale": (10.0, 6.0),  # measured (vae/README.md)
    },
}
# The KL weight of an unset TrainConfig.beta: the paper's strategies', the baselines' (the standard ELBO's). At 0.01
# the baselines, trained on several stored demonstrations of a class at once, use the latent (KL 19 nats after 12
# of one class) and their prior samples fall outside the demonstrations (measured in vae/README.md).
BETA = {"paper": 1e-2, "baseline": 1.0}
# Moment decays of an unset TrainConfig.betas, per optimiser (sgd ignores them). Deviation for adam: (0.0, 0.9) -
# momentum spans two demos and averages their phases away. AdaBelief's own (beta1 = 0 makes its belief term vanish).
BETAS = {"adam": (0.0, 0.9), "adabelief": (0.9, 0.999), "sgd": (0.0, 0.9)}


def resolve(strategy: str, model: ModelConfig | None = None, train: TrainConfig | None = None,
            replay: StrategyConfig | None = None) -> tuple[ModelConfig, TrainConfig, StrategyConfig]:
    """The configs ``strategy`` runs with (None: the defaults): no field left None. A field given explicitly at its
    resolved value gives the same result as leaving it unset."""
    if strategy not in STRATEGIES:
        raise ConfigError(f"strategy: {strategy!r} is not one of {STRATEGIES}")
    kind = int(strategy != "class-specific")
    model, train, replay = model or ModelConfig(), train or TrainConfig(), replay or StrategyConfig()
    model = replace(model, **_unset(model, "model", kind))
    train = replace(train, **_unset(train, "train", kind))
    if train.betas is None:
        train = replace(train, betas=BETAS[train.optimizer])
    if train.beta is None:
        train = replace(train, beta=BETA["baseline" if strategy in BASELINES else "paper"])
    if replay.retrain_repetitions is None:
        replay = replace(replay, retrain_repetitions=train.repetitions)
    check_budget(model, train.batch_size * train.k_samples, "TrainConfig.batch_size * k_samples")
    return model, train, replay


def _unset(cfg: ModelConfig | TrainConfig, section: str, kind: int) -> dict[str, Any]:
    """The per-strategy values (`PER_STRATEGY`) of the fields ``cfg`` leaves None."""
    return {name: values[kind] for name, values in PER_STRATEGY[section].items() if getattr(cfg, name) is None}


def check_temperature(value: float, name: str = "temperature") -> float:
    """``value`` if it is a sampling temperature (`TEMPERATURE`), else a ConfigError naming ``name`` and the value."""
    if not TEMPERATURE.test(value):
        raise ConfigError(f"{name}: {value!r} is invalid ({TEMPERATURE.text})")
    return value
