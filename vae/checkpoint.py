"""Checkpoint folders of a strategy, written atomically and verified on load.

Files: ``config.json`` (strategy name, seed, the three configs), ``state.json`` (class tables, lengths
seen, optimiser hyper-parameters and step counters, strategy extras), ``model.safetensors`` (weights and
moving averages of every VAE, the replay snapshot, stored demonstrations), ``optimizer.safetensors``
(optimiser moments and the RNG states), ``manifest.json`` (SHA-256 of the other files). The
folder is filled under a temporary name and renamed into place. Nothing is unpickled.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from vae.config import ConfigError, ModelConfig, StrategyConfig, TrainConfig
from vae.errors import VaeError
from validation import conforms, integer, parse_json

FORMAT = "pepper-imitation-vae/2"  # 2: config.json in the manifest, phase moments stored
MAX_JSON_BYTES = 64 * 1024 * 1024  # state.json holds the class tables and the stored demonstrations' lengths
HASHED = ("config.json", "state.json", "model.safetensors", "optimizer.safetensors")
SEED_RULE = integer(0, 2**53)  # trainer seeds are derived as seed * 1000 + k
# The structure of each JSON file (`validation.conforms`), checked before any of it is used.
CONFIG_SHAPE = {"format": str, "strategy": str, "seed": int, "model": {str: Any}, "train": {str: Any},
                "strategy_config": {str: Any}}
MANIFEST_SHAPE = {name: str for name in HASHED}
_OPTIMIZER_SHAPE = {"state": {str: {str: {str: Any}}}, "param_groups": [{str: Any}]}
STATE_SHAPE = {"classes": [str], "extra": {str: Any}, "learners": [
    {"labels": [str], "lengths": [[int]], "moments": [[float]], "optimizer": _OPTIMIZER_SHAPE}]}


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _write_json(path: Path, obj: Any) -> None:
    path.write_text(json.dumps(obj, indent=2, allow_nan=False) + "\n")


def _split_optimizer(sd: dict, prefix: str, tensors: dict[str, torch.Tensor]) -> dict:
    """Optimiser state dict -> JSON part; its tensors go to ``tensors`` under ``prefix``."""
    state = {}
    for pid, entries in sd["state"].items():
        state[str(pid)] = {}
        for key, value in entries.items():
            if isinstance(value, torch.Tensor):
                tensors[f"{prefix}.{pid}.{key}"] = value.detach().clone().contiguous()
                state[str(pid)][key] = {"tensor": f"{prefix}.{pid}.{key}"}
            else:
                state[str(pid)][key] = {"value": value}
    return {"state": state, "param_groups": sd["param_groups"]}


def _join_optimizer(meta: dict, tensors: dict[str, torch.Tensor]) -> dict:
    state = {}
    for pid, entries in meta["state"].items():
        state[int(pid)] = {k: tensors[v["tensor"]] if "tensor" in v else v["value"] for k, v in entries.items()}
    return {"state": state, "param_groups": meta["param_groups"]}


def _save_tensors(tensors: dict[str, torch.Tensor], path: Path) -> None:
    """safetensors' writer reports a full disk as SafetensorError; it is an I/O failure naming the file."""
    try:
        save_file(tensors, str(path))
    except SafetensorError as exc:
        raise OSError(f"{path}: cannot write ({exc})") from None


def _fill(folder: Path, strategy: Any) -> None:
    weights: dict[str, torch.Tensor] = {}
    optim: dict[str, torch.Tensor] = {"rng.init": strategy.init_rng.state}
    learners = []
    for i, learner in enumerate(strategy.learners):
        # clone: the trainer keeps the weights as views of one flat buffer, which safetensors refuses to share
        weights.update({f"learner{i}.{k}": v.clone() for k, v in learner.model.state_dict().items()})
        if learner.trainer.average is not None:
            weights.update({f"average{i}.{k}": v.clone() for k, v in learner.trainer.average.state_dict().items()})
        optim[f"rng.learner{i}"] = learner.trainer.rng.state
        learners.append({
            "labels": learner.labels,
            "lengths": learner.lengths,
            "moments": learner.moments,
            "optimizer": _split_optimizer(learner.trainer.optimizer.state_dict(), f"optim{i}", optim),
        })
    extra_meta, extra_tensors = strategy.extra_state()
    weights.update({k: v.contiguous() for k, v in extra_tensors.items()})
    _write_json(folder / "config.json", {
        "format": FORMAT,
        "strategy": strategy.name,
        "seed": strategy.seed,
        "model": strategy.model_cfg.to_dict(),
        "train": strategy.train_cfg.to_dict(),
        "strategy_config": strategy.strategy_cfg.to_dict(),
    })
    _write_json(folder / "state.json", {"classes": strategy.classes, "learners": learners, "extra": extra_meta})
    _save_tensors(weights, folder / "model.safetensors")
    _save_tensors(optim, folder / "optimizer.safetensors")
    _write_json(folder / "manifest.json", {name: _sha256(folder / name) for name in HASHED})


def write_checkpoint(directory: Path, strategy: Any) -> Path:
    """Write ``strategy`` to ``directory`` atomically (temporary folder, then rename over the old one)."""
    if directory.exists() and not directory.is_dir():
        raise VaeError(f"{directory}: exists and is not a folder")
    directory.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{directory.name}.", suffix=".tmp", dir=directory.parent))
    try:
        _fill(tmp, strategy)
        for f in tmp.iterdir():
            with open(f, "rb") as fh:
                os.fsync(fh.fileno())
        if directory.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{directory.name}.", suffix=".old", dir=directory.parent))
            os.replace(directory, old / "ckpt")
            os.replace(tmp, directory)
            shutil.rmtree(old)
        else:
            os.replace(tmp, directory)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return directory


def _read_json(path: Path, shape: Any, what: str) -> Any:
    """A JSON file of the checkpoint, bounded, its nesting capped, of the structure ``shape``."""
    if not path.is_file():  # also refuses a FIFO or a device behind the name
        raise VaeError(f"{path}: missing (not a complete checkpoint folder)")
    if path.stat().st_size > MAX_JSON_BYTES:
        raise VaeError(f"{path}: {path.stat().st_size} bytes, more than the {MAX_JSON_BYTES} allowed")
    try:
        text = path.read_text()
    except UnicodeDecodeError as exc:
        raise VaeError(f"{path}: not valid JSON (not UTF-8 at byte {exc.start})") from None
    doc = parse_json(text, str(path), VaeError)
    if not conforms(doc, shape):
        raise VaeError(f"{path}: not {what}")
    return doc


def _load_tensors(path: Path) -> dict[str, torch.Tensor]:
    try:
        return load_file(str(path))
    except (SafetensorError, OSError) as exc:
        raise VaeError(f"{path}: unreadable safetensors file ({exc})") from None


def _with_prefix(weights: dict[str, torch.Tensor], prefix: str) -> dict[str, torch.Tensor]:
    return {k[len(prefix):]: v for k, v in weights.items() if k.startswith(prefix)}


def read_checkpoint(directory: Path, factory: Callable[..., Any], accept: Any = None) -> Any:
    """Rebuild the strategy saved in ``directory`` with ``factory`` (``make_strategy``); verify everything."""
    if not directory.is_dir():
        raise VaeError(f"{directory}: checkpoint folder not found")
    cfg_path = directory / "config.json"
    cfg = _read_json(cfg_path, {str: Any}, "a JSON object")
    if cfg.get("format") != FORMAT:  # the format first: an older checkpoint is named as such, not as corrupted
        raise VaeError(f"{cfg_path}: field 'format' is {str(cfg.get('format'))[:40]!r}, expected {FORMAT!r} (a "
                       "checkpoint of another version of the learner)")
    if not conforms(cfg, CONFIG_SHAPE) or not SEED_RULE.test(cfg["seed"]):
        raise VaeError(f"{cfg_path}: not a learner config (fields {sorted(CONFIG_SHAPE)}, seed "
                       f"{SEED_RULE.text.removeprefix('must be ')})")
    manifest = _read_json(directory / "manifest.json", MANIFEST_SHAPE, f"a manifest of {list(HASHED)} -> SHA-256")
    for name in HASHED:
        path = directory / name
        if not path.is_file():
            raise VaeError(f"{path}: missing (not a complete checkpoint folder)")
        if _sha256(path) != manifest.get(name):
            raise VaeError(f"{path}: checksum mismatch with manifest.json (corrupted or truncated)")
    model_cfg = ModelConfig.from_stored(cfg["model"], f"{cfg_path}: model")
    train_cfg = TrainConfig.from_stored(cfg["train"], f"{cfg_path}: train")
    strategy_cfg = StrategyConfig.from_stored(cfg["strategy_config"], f"{cfg_path}: strategy_config")
    try:
        strategy = factory(cfg["strategy"], model_cfg, train_cfg, strategy_cfg, accept=accept, seed=cfg["seed"])
    except ConfigError as exc:
        raise ConfigError(f"{cfg_path}: {exc}") from None
    state_path = directory / "state.json"
    state = _read_json(state_path, STATE_SHAPE, "a learner state (classes, learners, extra)")
    weights = _load_tensors(directory / "model.safetensors")
    optim = _load_tensors(directory / "optimizer.safetensors")
    try:
        for i, saved in enumerate(state["learners"]):
            learner = strategy.new_learner()
            for label in saved["labels"]:
                learner.add(label)
            learner.lengths = [list(map(int, x)) for x in saved["lengths"]]
            learner.moments = [list(map(float, x)) for x in saved["moments"]]
            prefix = f"learner{i}."
            learner.model.load_state_dict(_with_prefix(weights, prefix))
            if learner.trainer.average is not None:
                learner.trainer.average.load_state_dict(_with_prefix(weights, f"average{i}."))
            learner.trainer.load_optimizer(_join_optimizer(saved["optimizer"], optim))
            learner.trainer.rng.state = optim[f"rng.learner{i}"]
        strategy.init_rng.state = optim["rng.init"]
        strategy.load_extra_state(state["extra"], weights)
    except (RuntimeError, KeyError, ValueError, TypeError) as exc:
        detail = " ".join(str(exc).split("\n")[:2]).replace("\t", "")
        raise VaeError(f"{directory}: does not match config.json ({type(exc).__name__}: {detail})") from None
    return strategy
