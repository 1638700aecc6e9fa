"""A user's class spec (not shipped) for the tests of `--specs DIR`."""

from __future__ import annotations

from pathlib import Path

import yaml

MINE = {
    "label": "mine",
    "description": "both arms raised straight up and held",
    "joints": {
        "LShoulderRoll": {"keyframes": [[0, 10], [0.3, 170], [1, 170]], "offset": [-5, 5]},
        "LElbowRoll": {"keyframes": [[0, -5], [1, -5]], "sine": {"amplitude": [0.5, 5], "periods": 1.5}},
        "RShoulderRoll": {"keyframes": [[0, -10], [0.3, -170], [1, -170]], "offset": [-5, 5]},
        "RElbowRoll": {"keyframes": [[0, 5], [1, 5]], "sine": {"amplitude": [0.5, 5], "periods": 1.5}},
    },
}


def spec_folder(root: Path, spec: dict = MINE) -> Path:
    """``root/my_specs`` holding ``spec`` as mine.yaml."""
    folder = root / "my_specs"
    folder.mkdir(exist_ok=True)
    (folder / "mine.yaml").write_text(yaml.safe_dump(spec))
    return folder
