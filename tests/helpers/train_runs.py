"""Train runs for tests: the session loop with the train protocol, as `pepper-imitate train` starts it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from experiments.run.config import RunConfig
from experiments.run.session import start_run


def train_report(data: Path | str, strategy: str, out: Path, **settings: Any) -> dict[str, Any]:
    """Run ``strategy`` on ``data``'s training split into ``out`` (no executed samples, videos or plots unless
    ``settings`` say so); returns the report."""
    options: dict[str, Any] = {"n_executed": 0, "videos": False, "plots": False, "checkpoints": "class", **settings}
    if "classes" in options:
        options["classes"] = tuple(options["classes"])
    cfg = RunConfig(protocol="train", data=str(data), strategy=strategy, **options)
    return start_run(cfg, out, progress=False)
