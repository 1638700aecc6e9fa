"""The README's Python API example runs as written (the shared data path swapped for the one found here)."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_the_api_example_runs(icdl_dir: Path, capsys) -> None:
    text = (REPO / "README.md").read_text()
    block = re.search(r"<!-- example:api -->\s*```python\n(.*?)```", text, re.S)
    assert block is not None, "README lost its API example"
    code = block.group(1).replace('"../shared/datasets/icdl2022"', repr(str(icdl_dir)))
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    safe, worst = capsys.readouterr().out.split()
    assert safe in ("True", "False") and float(worst) >= 0.0
    assert namespace["env"].action_space.shape == (10,)
    assert namespace["action"].commanded_rad.shape[1] == 10


def test_the_own_gesture_example_is_a_spec_folder() -> None:
    from pepper_sim.demonstrator.spec import load_specs

    text = (REPO / "README.md").read_text()
    assert "cp docs/examples/my_specs/touchdown.yaml my_specs/" in text
    spec = load_specs(REPO / "docs" / "examples" / "my_specs")["touchdown"]
    assert spec.shoulder_stop == 180 and max(k[1] for k in spec.joints["LShoulderRoll"].keyframes) == 170
