"""A small real learner checkpoint, and re-signing one whose files a test changed."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from tests.helpers.learner_data import SMALL_MODEL, SMALL_TRAIN, demos
from vae.checkpoint import write_checkpoint
from vae.config import StrategyConfig
from vae.strategies import make_strategy


def small_checkpoint(directory: Path) -> Path:
    """A replay-continuous learner that saw one wave demonstration, written to ``directory``."""
    strategy = make_strategy("replay-continuous", SMALL_MODEL, SMALL_TRAIN, StrategyConfig(), seed=7)
    strategy.observe(demos(0, 1), "wave")
    return write_checkpoint(directory, strategy)


def rehash(folder: Path) -> None:
    """Recompute manifest.json so that a mutated file reaches its parser instead of the checksum check."""
    manifest_path = folder / "manifest.json"
    manifest = json.loads(manifest_path.read_text())
    for name in manifest:
        manifest[name] = hashlib.sha256((folder / name).read_bytes()).hexdigest()
    manifest_path.write_text(json.dumps(manifest))
