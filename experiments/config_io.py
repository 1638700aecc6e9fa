"""YAML -> the learner's config dataclasses; every error names the file, the field and the value.

A learner config file has up to three mappings, each optional (grid specs use the same section names)::

    model:  {latent_dim: 12, d_model: 64, ...}       # vae.config.ModelConfig
    train:  {lr: 0.002, beta: 0.001, ...}             # vae.config.TrainConfig
    replay: {replay_ratio: 1.0, ...}                  # vae.config.StrategyConfig (the replay strategies' settings)
"""

from __future__ import annotations

import os
from typing import Any

from pepper_sim.files.yaml_reader import read_yaml
from vae.config import ConfigError, ModelConfig, StrategyConfig, TrainConfig

SECTIONS = {"model": ModelConfig, "train": TrainConfig, "replay": StrategyConfig}


def learner_configs(doc: Any, source: str = "<dict>") -> dict[str, Any]:
    """{"model", "train", "replay"} config objects from a parsed document (absent sections: defaults)."""
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise ConfigError(f"{source}: the document must be a mapping with sections {list(SECTIONS)}, "
                          f"got {type(doc).__name__}")
    unknown = sorted(set(doc) - set(SECTIONS))
    if unknown:
        raise ConfigError(f"{source}: unknown section {unknown[0]!r} (known: {list(SECTIONS)})")
    out = {}
    for name, cls in SECTIONS.items():
        section = doc.get(name) or {}
        out[name] = cls.from_dict(section, f"{source}: section '{name}'")
    return out


def read_learner_document(path: str | os.PathLike[str]) -> dict[str, Any]:
    """A learner YAML file as its validated plain sections {"model": {...}, "train": {...}, "replay": {...}}."""
    doc = read_yaml(path, "learner config") or {}
    learner_configs(doc, str(path))
    return {name: dict(doc.get(name) or {}) for name in SECTIONS if doc.get(name)}


def load_learner_config(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a learner YAML file into {"model": ModelConfig, "train": TrainConfig, "replay": StrategyConfig}."""
    return learner_configs(read_yaml(path, "learner config"), str(path))
