"""YAML -> the learner's config dataclasses; every error names the file, the field and the value.

A learner config file has up to three mappings, each optional (grid specs use the same section names)::

    model:  {latent_dim: 12, d_model: 64, ...}       # vae.config.ModelConfig
    train:  {lr: 0.002, beta: 0.001, ...}             # vae.config.TrainConfig
    replay: {replay_ratio: 1.0, ...}                  # vae.config.StrategyConfig (the replay strategies' settings)

`teach` and `train` also take ``SECTION.FIELD=VALUE`` overrides (``train.lr=0.001``), applied over the file's
sections, each value read as a YAML scalar and checked by the same rules (`apply_overrides`).
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from typing import Any

from pepper_sim.files.yaml_reader import YamlFileError, parse_yaml, read_yaml
from vae.config import ConfigError, ModelConfig, StrategyConfig, TrainConfig

SECTIONS = {"model": ModelConfig, "train": TrainConfig, "replay": StrategyConfig}
OVERRIDE = re.compile(r"^(?P<section>[A-Za-z_]\w*)\.(?P<field>[A-Za-z_]\w*)=(?P<value>.*)$", re.DOTALL)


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


def apply_overrides(doc: Mapping[str, Any], items: Sequence[str]) -> dict[str, Any]:
    """Learner sections ``doc`` with each ``SECTION.FIELD=VALUE`` of ``items`` applied in turn (VALUE read as a YAML
    scalar: ``0.001``, ``1e-3``, ``true``, ``[1, 2]``), validated after each; errors name the item."""
    out = {name: dict(doc.get(name) or {}) for name in SECTIONS}
    for item in items:
        match = OVERRIDE.match(item)
        if match is None:
            raise ConfigError(f"override {item!r}: expected SECTION.FIELD=VALUE with a section of {list(SECTIONS)}")
        section, field = match["section"], match["field"]
        if section not in SECTIONS:
            raise ConfigError(f"override {item!r}: unknown section {section!r} (known: {list(SECTIONS)})")
        try:
            value = parse_yaml(match["value"], f"override {item!r}")
        except YamlFileError as exc:
            raise ConfigError(str(exc)) from None
        out[section][field] = value
        learner_configs(out, f"override {item!r}")
    return {name: values for name, values in out.items() if values}


def learner_document(path: str | os.PathLike[str] | None, overrides: Sequence[str] = ()) -> dict[str, Any]:
    """The validated learner sections of a YAML file (None: no file) with ``overrides`` applied over them."""
    return apply_overrides({} if path is None else read_learner_document(path), overrides)
