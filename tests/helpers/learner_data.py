"""Small synthetic demonstrations for the learner's unit tests (normalised units, like the real data / 180)."""

from __future__ import annotations

import numpy as np

from vae.config import ModelConfig, TrainConfig

# A small, fast learner for unit tests (the defaults are exercised by the learning-curve regression).
SMALL_MODEL = ModelConfig(d_model=16, ff_size=32, heads=2, latent_dim=4)
SMALL_TRAIN = TrainConfig(repetitions=2, output_lr_scale=3.0)


def wave_like(rng: np.random.Generator, length: int, offset: float = 0.3, amplitude: float = 0.2) -> np.ndarray:
    """A (length, 4) periodic sequence with a random phase: two oscillating and two still joints."""
    t = np.arange(length) / length * 2 * np.pi * 3 + rng.uniform(0, 2 * np.pi)
    out = np.stack([offset + 0.02 * np.sin(t), -offset + amplitude * np.sin(t),
                    -0.1 + 0.01 * np.cos(t), 0.05 + amplitude * np.cos(t)], axis=1)
    return out.astype(np.float32)


def demos(seed: int, n: int, offset: float = 0.3) -> list[np.ndarray]:
    """n synthetic demonstrations of 27..33 frames."""
    rng = np.random.default_rng(seed)
    return [wave_like(rng, int(rng.integers(27, 34)), offset) for _ in range(n)]
