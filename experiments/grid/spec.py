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
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from evaluation.intervals import DEFAULT_LEVEL, LEVELS
from experiments.config_io import SECTIONS
from experiments.errors import ExperimentError
from experiments.run.config import DEFAULT_CLASSES, labels_rule
from pepper_sim.files.shared_data import icdl2022_dir
from pepper_sim.files.yaml_reader import read_yaml
from vae.config import STRATEGIES, resolve
from validation import Rule, Validated, checked, choice, excerpt, integer, optional

# Spec sections are the learner YAML's (`experiments.config_io.SECTIONS`); `strategy` names the strategy itself.
TOP_KEYS = ("strategy", "classes", "demos")
MAX_TRIALS = 100_000  # the paper's full grid is 10368
# The classes in the data's own order (the ICDL folder's, sorted), the order of the paper's learning-curve figures;
# a teaching run uses the order the paper names them in (`DEFAULT_CLASSES`).
DATA_ORDER = tuple(sorted(DEFAULT_CLASSES))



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


def _seeds(value: Any) -> bool:
    return (isinstance(value, tuple | list) and len(value) > 0
            and all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in value)
            and len(set(value)) == len(value))


def _settings(value: Any) -> bool:
    """Base settings: top keys and sections (mappings of fields); the values are checked per trial."""
    if not isinstance(value, dict):
        return False
    for key, item in value.items():
        if key not in (*TOP_KEYS, *SECTIONS) or (key in SECTIONS and not isinstance(item, dict)):
            raise ExperimentError(f"GridSpec.base: {key}: {excerpt(item)} is invalid (keys: {[*TOP_KEYS, *SECTIONS]}, "
                                  "sections mappings of fields)")
    return True


def _axes(value: Any) -> bool:
    """Axes: mappings of an axis key to a non-empty list of values."""
    if not isinstance(value, tuple | list):
        return False
    for i, axes in enumerate(value):
        where = f"GridSpec.grid[{i}]"
        if not isinstance(axes, dict):
            raise ExperimentError(f"{where}: {excerpt(axes)} is invalid (must be a mapping of key -> list of values)")
        for key, values in axes.items():
            if not isinstance(values, list) or not values:
                raise ExperimentError(f"{where}.{key}: {excerpt(values)} is invalid (must be a non-empty list of "
                                      "values)")
            _split_key(key, where)
    return True


@dataclass(frozen=True)
class TrialSettings(Validated):
    """What one trial runs besides its seed and learner sections."""

    error = ExperimentError

    # The incremental strategy: class-specific by default, the learner of the paper's hyperparameter search (Table I,
    # Fig. 4-5); a teaching run defaults to replay-continuous, its best learner of a whole curriculum.
    strategy: str = checked("class-specific", choice(*STRATEGIES))
    # The curriculum (the data's own order by default: `DATA_ORDER`).
    classes: tuple[str, ...] = checked(DATA_ORDER, labels_rule())
    # Training demonstrations per class (None: all of the data's).
    demos: int | None = checked(None, optional(integer(1)))


@dataclass(frozen=True)
class GridSpec(Validated):
    """A validated grid: fixed base settings, axes to vary, seeds, and the ranking level."""

    error = ExperimentError

    # Dataset every trial trains and evaluates on (ICDL folder or motion file with a split).
    data: Path = checked(None, Rule(lambda v: isinstance(v, Path), "must be a path"))
    # Robustness level ("difficult", "medium", "easy") that ranks configs for the best-per-strategy table.
    level: str = checked(DEFAULT_LEVEL, choice(*LEVELS))
    # Seeds; every config runs once per seed.
    seeds: tuple[int, ...] = checked((0,), Rule(_seeds, "must be distinct non-negative integers", tuple))
    # Settings shared by all trials: strategy, classes, demos and the config sections.
    base: Mapping[str, Any] = checked(None, Rule(_settings, "must be a mapping"), factory=dict)
    # Axes: a list of {key: [values]} mappings; each is a cartesian product, the grid is their union.
    grid: tuple[dict[str, list[Any]], ...] = checked((), Rule(_axes, "must be a list of mappings", tuple))
    # Where the spec came from (for error messages).
    source: str = "<memory>"

    def size(self) -> int:
        """How many (config, seed) points the grid spells out, counted without expanding it."""
        return len(self.seeds) * sum(math.prod(len(v) for v in axes.values()) for axes in self.grid or ({},))

    def trials(self) -> list[Trial]:
        """Every (config, seed) of the grid once, in spec order; configs are built and validated here."""
        if self.size() > MAX_TRIALS:
            raise ExperimentError(f"{self.source}: field 'grid': {self.size()} trials exceed the maximum of "
                                  f"{MAX_TRIALS}")
        seen: dict[str, Trial] = {}
        for i, axes in enumerate(self.grid or ({},)):
            keys = list(axes)
            for combo in itertools.product(*(axes[k] for k in keys)):
                settings = _apply(self.base, dict(zip(keys, combo, strict=True)))
                where = f"{self.source}: grid[{i}] {excerpt(dict(zip(keys, combo, strict=True)), 120)}"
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
    fields = {**raw, "grid": [grid] if isinstance(grid, dict) else grid, "base": raw.get("base") or {},
              "data": resolve_data(data, Path.cwd(), "--data") if data is not None
              else resolve_data(raw.get("data"), path.parent, src), "source": src}
    return GridSpec.from_dict(fields, src)  # its errors name the file


def read_yaml_mapping(path: Path, what: str, known: tuple[str, ...]) -> dict[str, Any]:
    """A YAML file's top-level mapping (1e-3 read as a float); missing file, bad YAML or unknown keys raise."""
    raw = read_yaml(path, what)
    if not isinstance(raw, dict):
        raise ExperimentError(f"{path}: top level must be a mapping, got {type(raw).__name__}")
    unknown = sorted(set(raw) - set(known))
    if unknown:
        raise ExperimentError(f"{path}: unknown field {excerpt(unknown[0])} (known: {', '.join(known)})")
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
        raise ExperimentError(f"{source}: field 'data': {excerpt(value)} must be a path")
    path = (relative_to / Path(value)).resolve()
    if not path.exists():
        raise FileNotFoundError(f"{source}: field 'data': {str(path)!r} does not exist")
    return path


def resolve_params(settings: dict[str, Any], seed: int, where: str) -> dict[str, Any]:
    """Complete one trial's parameters and validate them: the trial settings and the learner's configs as the
    strategy runs them (`vae.config.resolve`), each section holding the fields that differ from the learner's
    defaults, so that a spelled-out default and an unset one are the same trial."""
    top = TrialSettings.from_dict({k: v for k, v in settings.items() if k in TOP_KEYS}, where)
    configs = {name: cls.from_dict(dict(settings.get(name) or {}), source=f"{where}: section '{name}'")
               for name, cls in SECTIONS.items()}
    resolved = dict(zip(SECTIONS, resolve(top.strategy, configs["model"], configs["train"], configs["replay"]),
                        strict=True))
    params: dict[str, Any] = {"strategy": top.strategy, "classes": list(top.classes), "demos": top.demos,
                              "seed": seed}
    for name, cls in SECTIONS.items():
        defaults = cls().to_dict()
        params[name] = {k: v for k, v in sorted(resolved[name].to_dict().items()) if v != defaults[k]}
    return json.loads(json.dumps(params))  # JSON-ready as stored (tuples as lists)


def _split_key(key: Any, where: str) -> tuple[str | None, str]:
    """`"model.latent_dim"` -> ("model", "latent_dim"); `"strategy"` -> (None, "strategy")."""
    if not isinstance(key, str):
        raise ExperimentError(f"{where}: axis key {excerpt(key)} must be a string")
    if key in TOP_KEYS:
        return None, key
    section, _, name = key.partition(".")
    if section not in SECTIONS or not name:
        raise ExperimentError(f"{where}: axis key {excerpt(key)} must be one of {TOP_KEYS} or SECTION.FIELD with "
                              f"SECTION in {list(SECTIONS)}")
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
