"""Grid specs: a YAML file -> a validated `GridSpec` -> the list of `Trial`s it stands for.

A spec file (see `experiments/configs/grid_small.yaml`)::

    data: null                # dataset folder or motion file (null: the shared ICDL 2022 data)
    level: medium             # robustness level that ranks the configs
    seeds: [0, 1]             # every config runs once per seed
    base:                     # settings shared by every trial
      strategy: class-specific
      classes: [dance]
      train: {repetitions: 5}
    grid:                     # axes: a mapping (one cartesian product) or a list of mappings (their union)
      model.latent_dim: [8, 12]
      train.optimizer: [adam, sgd]

Axis keys are ``strategy``, ``classes``, ``demos`` or ``SECTION.FIELD`` where SECTION is one of
`SECTIONS` and FIELD a field of the learner's config dataclass for it. Every trial's configs are
built (and so validated) when the spec is expanded, before anything runs.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from evaluation.intervals import LEVELS
from experiments.config_io import _Loader as YamlLoader  # the learner YAML's loader: reads 1e-3 as a float
from pepper_sim.bounded_read import read_bounded_text
from pepper_sim.labels import LABEL_RULE, is_label
from pepper_sim.shared_data import icdl2022_dir
from vae.config import STRATEGIES, ModelConfig, StrategyConfig, TrainConfig
from vae.strategies import (
    CLASS_SPECIFIC_LATENT,
    CLASS_SPECIFIC_REPETITIONS,
    MULTI_CLASS_LATENT,
    MULTI_CLASS_REPETITIONS,
)

# Spec section -> the learner's config dataclass. `replay` is what a learner YAML calls `strategy`
# (`experiments.config_io`); here `strategy` names the strategy itself.
SECTIONS = {"model": ModelConfig, "train": TrainConfig, "replay": StrategyConfig}
TOP_KEYS = ("strategy", "classes", "demos")
MAX_TRIALS = 100_000  # the paper's full grid is 10368
DEFAULT_CLASSES = ("dance", "fly", "wave")


class GridSpecError(ValueError):
    """A grid spec is malformed; the message names the file, the field and the value."""


@dataclass(frozen=True)
class Trial:
    """One train run of a grid: its id (a hash of its parameters) and the parameters themselves."""

    # Content hash of `params`: the same parameters always get the same id, whatever the grid around them.
    trial_id: str
    # {"strategy", "classes", "demos", "seed", "model", "train", "replay"}: JSON-ready; each section
    # holds the fields that differ from the learner's defaults (latent size and repetitions always spelled out).
    params: dict[str, Any]

    @property
    def config_key(self) -> str:
        """Id of the parameters without the seed: trials that differ only by seed share it."""
        return _digest({k: v for k, v in self.params.items() if k != "seed"})


@dataclass(frozen=True)
class GridSpec:
    """A validated grid: fixed base settings, axes to vary, seeds, and the ranking level."""

    # Dataset every trial trains and evaluates on (ICDL folder or motion file with a split).
    data: Path
    # Robustness level ("difficult", "medium", "easy") that ranks configs for the best-per-strategy table.
    level: str = "medium"
    # Seeds; every config runs once per seed.
    seeds: tuple[int, ...] = (0,)
    # Settings shared by all trials: strategy, classes, demos and the config sections.
    base: dict[str, Any] = field(default_factory=dict)
    # Axes: a list of {key: [values]} mappings; each is a cartesian product, the grid is their union.
    grid: tuple[dict[str, list[Any]], ...] = ()
    # Where the spec came from (for error messages).
    source: str = "<memory>"

    def __post_init__(self) -> None:
        if self.level not in LEVELS:
            raise GridSpecError(f"{self.source}: field 'level': {self.level!r} is not one of {sorted(LEVELS)}")
        if not self.seeds or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in self.seeds):
            raise GridSpecError(f"{self.source}: field 'seeds': {list(self.seeds)!r} must be non-negative integers")
        if len(set(self.seeds)) != len(self.seeds):
            raise GridSpecError(f"{self.source}: field 'seeds': {list(self.seeds)!r} has duplicates")
        _check_settings(self.base, f"{self.source}: field 'base'")
        for i, axes in enumerate(self.grid):
            where = f"{self.source}: field 'grid[{i}]'"
            if not isinstance(axes, dict):
                raise GridSpecError(f"{where}: must be a mapping of key -> list of values, got {axes!r}")
            for key, values in axes.items():
                if not isinstance(values, list) or not values:
                    raise GridSpecError(f"{where}.{key}: {values!r} must be a non-empty list of values")
                _split_key(key, where)

    def size(self) -> int:
        """How many (config, seed) points the grid spells out, counted without expanding it."""
        return len(self.seeds) * sum(math.prod(len(v) for v in axes.values()) for axes in self.grid or ({},))

    def trials(self) -> list[Trial]:
        """Every (config, seed) of the grid once, in spec order; configs are built and validated here."""
        if self.size() > MAX_TRIALS:
            raise GridSpecError(f"{self.source}: field 'grid': {self.size()} trials exceed the maximum of {MAX_TRIALS}")
        seen: dict[str, Trial] = {}
        for i, axes in enumerate(self.grid or ({},)):
            keys = list(axes)
            for combo in itertools.product(*(axes[k] for k in keys)):
                settings = _apply(self.base, dict(zip(keys, combo, strict=True)))
                where = f"{self.source}: grid[{i}] {dict(zip(keys, combo, strict=True))}"
                for seed in self.seeds:
                    params = resolve_params(settings, seed, where)
                    trial = Trial(trial_id=_digest(params), params=params)
                    seen.setdefault(trial.trial_id, trial)
        return list(seen.values())


def load_grid_spec(path: str | os.PathLike[str], data: str | os.PathLike[str] | None = None) -> GridSpec:
    """Read a grid YAML file. `data` (relative to the working folder) overrides its `data` field (relative to it)."""
    path = Path(path)
    src = str(path)
    raw = read_yaml_mapping(path, "grid spec", ("base", "data", "grid", "level", "seeds"))
    grid = raw.get("grid") or []
    if isinstance(grid, dict):
        grid = [grid]
    if not isinstance(grid, list):
        raise GridSpecError(f"{src}: field 'grid': must be a mapping or a list of mappings, got {grid!r}")
    base = raw.get("base") or {}
    if not isinstance(base, dict):
        raise GridSpecError(f"{src}: field 'base': must be a mapping, got {base!r}")
    seeds = raw.get("seeds", [0])
    if not isinstance(seeds, list):
        raise GridSpecError(f"{src}: field 'seeds': must be a list of integers, got {seeds!r}")
    return GridSpec(
        data=resolve_data(data, Path.cwd(), "--data") if data is not None else resolve_data(raw.get("data"),
                                                                                             path.parent, src),
        level=raw.get("level", "medium"),
        seeds=tuple(seeds),
        base=base,
        grid=tuple(grid),
        source=src,
    )


def read_yaml_mapping(path: Path, what: str, known: tuple[str, ...]) -> dict[str, Any]:
    """A YAML file's top-level mapping (1e-3 read as a float); missing file, bad YAML or unknown keys raise."""
    try:
        raw = yaml.load(read_bounded_text(path, what=what), Loader=YamlLoader)
    except (yaml.YAMLError, RecursionError) as exc:
        raise GridSpecError(f"{path}: not valid YAML ({exc})") from None
    if not isinstance(raw, dict):
        raise GridSpecError(f"{path}: top level must be a mapping, got {type(raw).__name__}")
    unknown = sorted(set(raw) - set(known))
    if unknown:
        raise GridSpecError(f"{path}: unknown field {unknown[0]!r} (known: {', '.join(known)})")
    return raw


def resolve_data(value: Any, relative_to: Path, source: str) -> Path:
    """The dataset path: `value` (relative to `relative_to`), or the shared ICDL 2022 folder when None."""
    if value is None:
        found = icdl2022_dir()
        if found is None:
            raise FileNotFoundError(f"{source}: field 'data' is unset and the shared ICDL 2022 dataset is absent "
                                    "(set PEPPER_IMITATION_SHARED or give --data)")
        return found
    if not isinstance(value, str | os.PathLike):
        raise GridSpecError(f"{source}: field 'data': {value!r} must be a path")
    path = (relative_to / Path(value)).resolve()
    if not path.exists():
        raise FileNotFoundError(f"{source}: field 'data': {str(path)!r} does not exist")
    return path


def resolve_params(settings: dict[str, Any], seed: int, where: str) -> dict[str, Any]:
    """Complete one trial's parameters and validate them by building the learner's config dataclasses."""
    strategy = settings.get("strategy", "class-specific")
    if strategy not in STRATEGIES:
        raise GridSpecError(f"{where}: field 'strategy': {strategy!r} is not one of {STRATEGIES}")
    classes = settings.get("classes", list(DEFAULT_CLASSES))
    if not isinstance(classes, list) or not classes or not all(is_label(c) for c in classes):
        raise GridSpecError(f"{where}: field 'classes': {classes!r} must be a non-empty list of labels "
                            f"(ASCII {LABEL_RULE})")
    demos = settings.get("demos")
    if demos is not None and (not isinstance(demos, int) or isinstance(demos, bool) or demos < 1):
        raise GridSpecError(f"{where}: field 'demos': {demos!r} must be null or an integer >= 1")
    params: dict[str, Any] = {"strategy": strategy, "classes": list(classes), "demos": demos, "seed": seed}
    implied = strategy_defaults(strategy)
    for section, cls in SECTIONS.items():
        full = cls.from_dict(dict(settings.get(section) or {}), source=f"{where}: section '{section}'").to_dict()
        for name, value in implied.get(section, {}).items():
            full[name] = value if full[name] is None else full[name]
        defaults = cls().to_dict()
        params[section] = {k: v for k, v in sorted(full.items()) if v != defaults[k]}
    return params


def strategy_defaults(strategy: str) -> dict[str, dict[str, int]]:
    """The values the learner gives unset (None) fields for `strategy`: the paper's latent size and repetitions.

    Trial parameters spell them out, so a trial that leaves them unset and one that gives the same values
    explicitly are the same trial (one id, run once).
    """
    if strategy == "class-specific":
        return {"model": {"latent_dim": CLASS_SPECIFIC_LATENT}, "train": {"repetitions": CLASS_SPECIFIC_REPETITIONS}}
    return {"model": {"latent_dim": MULTI_CLASS_LATENT}, "train": {"repetitions": MULTI_CLASS_REPETITIONS}}


def _check_settings(settings: dict[str, Any], where: str) -> None:
    for key, value in settings.items():
        if key in SECTIONS:
            if not isinstance(value, dict):
                raise GridSpecError(f"{where}.{key}: must be a mapping of fields, got {value!r}")
        elif key not in TOP_KEYS:
            raise GridSpecError(f"{where}: unknown key {key!r} (known: {[*TOP_KEYS, *SECTIONS]})")


def _split_key(key: Any, where: str) -> tuple[str | None, str]:
    """`"model.latent_dim"` -> ("model", "latent_dim"); `"strategy"` -> (None, "strategy")."""
    if not isinstance(key, str):
        raise GridSpecError(f"{where}: axis key {key!r} must be a string")
    if key in TOP_KEYS:
        return None, key
    section, _, name = key.partition(".")
    if section not in SECTIONS or not name:
        raise GridSpecError(f"{where}: axis key {key!r} must be one of {TOP_KEYS} or SECTION.FIELD with SECTION "
                            f"in {list(SECTIONS)}")
    return section, name


def _apply(base: dict[str, Any], point: dict[str, Any]) -> dict[str, Any]:
    """The base settings with one grid point's axis values laid over them."""
    settings = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    for key, value in point.items():
        section, name = _split_key(key, "grid")
        if section is None:
            settings[name] = value
        else:
            settings.setdefault(section, {})[name] = value
    return settings


def _digest(obj: Any) -> str:
    """A short stable hash of a JSON-ready object (sorted keys)."""
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"))
    return hashlib.sha1(text.encode()).hexdigest()[:12]
