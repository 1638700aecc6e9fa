"""Your own classes in every command: `--specs DIR` on demo, teach, stats and the envs; bad specs: one line, exit 2."""

from __future__ import annotations

import json

import cv2
import gymnasium as gym
import numpy as np
import pytest
import yaml

import pepper_sim.envs
from experiments.cli import main
from experiments.run.sources import SPECS_COPY, SyntheticDemos, run_specs
from pepper_sim.errors import PepperSimError
from pepper_sim.files.motion_file import read_motions
from tests.helpers.user_specs import MINE, spec_folder


@pytest.fixture
def specs(tmp_path):
    return spec_folder(tmp_path)


def _bad(tmp_path, name: str, doc) -> str:
    folder = tmp_path / name
    folder.mkdir()
    if doc is not None:
        (folder / f"{name}.yaml").write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc))
    return str(folder)


def _joint(value: dict) -> dict:
    return MINE | {"joints": MINE["joints"] | {"LShoulderRoll": value}}


BAD = {  # folder name -> (content, what the one error line names)
    "out_of_range": (_joint({"keyframes": [[0, 10], [1, 200]]}),
                     "field 'joints.LShoulderRoll.keyframes[1]': [1, 200] has an angle outside [-180, 180]"),
    "wrong_type": (MINE | {"noise_deg": "loud"}, "field 'noise_deg': 'loud' is not a number"),
    "unknown_field": (MINE | {"tempo": 3}, "field 'tempo': 3 is an unknown field"),
    "clash": (MINE | {"label": "wave"}, "field 'label': 'wave' is already defined by "),
    "no_spec": (None, "field 'specs': "),
    "not_yaml": ("label: [unclosed", "not valid YAML"),
}


@pytest.mark.parametrize("name", list(BAD))
@pytest.mark.parametrize("command", ["demo", "teach"])
def test_bad_specs_are_one_line_and_exit_2(tmp_path, capsys, name, command):
    doc, named = BAD[name]
    folder = _bad(tmp_path, name, doc)
    out = tmp_path / "out.npz"
    args = (["demo", "--specs", folder, "--label", "wave", "-n", "1", "--out", str(out)] if command == "demo" else
            ["teach", "--specs", folder, "--classes", "wave", "--out", str(tmp_path / "run"), "--quiet"])
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and named in err
    assert folder in err  # the file (or, for an empty folder, the folder) is named
    assert not out.exists() and not (tmp_path / "run").exists()


def test_preview_draws_the_template_as_a_contact_sheet(tmp_path, specs, capsys):
    sheet = tmp_path / "mine.png"
    assert main(["demo", "--specs", str(specs), "--preview", "mine,wave", "--frames", "5", "--scale", "0.5",
                 "--out", str(sheet)]) == 0
    image = cv2.imread(str(sheet))
    assert image.shape == (2 * (22 + 120), 5 * 160, 3)
    assert main(["demo", "--preview", str(specs / "mine.yaml"), "--out", str(tmp_path / "file.png")]) == 0
    capsys.readouterr()
    assert main(["demo", "--preview", "nothing", "--out", str(tmp_path / "x.png")]) == 2
    assert "'nothing' is neither a spec file" in capsys.readouterr().err
    assert main(["demo", "--preview", "wave", "--out", str(tmp_path / "x.npz")]) == 2


def test_teach_your_own_class_beside_a_shipped_one(tmp_path, specs):
    run = tmp_path / "run"
    assert main(["teach", "--specs", str(specs), "--classes", "mine,wave", "--max-demos", "2", "--samples", "8",
                 "-k", "2", "--judge-demos", "4,2", "--no-video", "--out", str(run), "--quiet"]) == 0
    report = json.loads((run / "report.json").read_text())
    assert list(report["summary"]["classes"]) == ["mine", "wave"]
    assert report["config"]["specs"] == str(specs.resolve())
    assert sorted(read_motions(run / "judge_demos.npz").classes) == ["mine", "wave"]
    assert main(["teach", "--data", str(run / "judge_demos.npz"), "--specs", str(specs), "--out",
                 str(tmp_path / "r2")]) == 2  # recorded data brings its own classes


def test_stats_of_synthetic_classes(tmp_path, specs, capsys):
    out = tmp_path / "intervals.json"
    assert main(["stats", "--specs", str(specs), "--classes", "mine", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "mine     train" in printed and "mine     test" in printed
    assert list(json.loads(out.read_text())["classes"]) == ["mine"]
    assert main(["stats", str(out), "--classes", "mine"]) == 2


def test_envs_take_a_spec_folder(specs):
    env = gym.make("PepperImitation-v0", label="mine", specs=str(specs))
    obs, _ = env.reset(seed=0)
    assert obs["reference"].shape == (10,)
    env.close()
    assert ("pepper", "imitate_mine") in pepper_sim.envs.tasks(specs)
    pepper_sim.envs.load("pepper", "imitate_mine", specs=specs).close()
    with pytest.raises(PepperSimError, match="specs=DIR adds your own"):
        pepper_sim.envs.make_gym_env(label="mine")
    with pytest.raises(PepperSimError, match="imitate_mine"):
        pepper_sim.envs.load("pepper", "imitate_mine")


def test_a_resumed_run_performs_the_specs_it_started_with(tmp_path, specs):
    run = tmp_path / "run"
    def first_demo(folder):
        return SyntheticDemos(0, ("mine",), 4, 2, folder, run_specs(str(specs), folder)).demo("mine", 0)

    started = first_demo(run)
    assert (run / SPECS_COPY / "mine.yaml").read_text() == (specs / "mine.yaml").read_text()
    assert not list(run.glob(f".{SPECS_COPY}.*"))  # the copy appears whole, no temporary left
    low = _joint({"keyframes": [[0, 10], [0.3, 60], [1, 60]], "offset": [-5, 5]})
    (specs / "mine.yaml").write_text(yaml.safe_dump(low))  # the user edits the spec while the run is stopped
    resumed = first_demo(run)
    np.testing.assert_array_equal(resumed.angles_deg, started.angles_deg)
    fresh = first_demo(tmp_path / "new")  # a new run performs the edited spec
    assert fresh.angles_deg[0, :, 0].max() < started.angles_deg[0, :, 0].max() - 45.0
