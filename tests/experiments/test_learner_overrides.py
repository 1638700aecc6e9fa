"""SECTION.FIELD=VALUE overrides of the learner settings on `teach` and `train`: the YAML file's rules, one error."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from experiments.cli import main
from experiments.config_io import apply_overrides, learner_document
from vae.config import ConfigError


def test_values_are_read_as_yaml_scalars_and_go_over_the_file(tmp_path: Path) -> None:
    path = tmp_path / "learner.yaml"
    path.write_text("model: {latent_dim: 8}\ntrain: {lr: 0.01, beta: 0.002}\n")
    doc = learner_document(path, ["train.lr=1e-3", "model.latent_dim=16", "replay.replay_ratio=0.5",
                                  "train.standardized_loss=false"])
    assert doc == {"model": {"latent_dim": 16}, "train": {"lr": 0.001, "beta": 0.002, "standardized_loss": False},
                   "replay": {"replay_ratio": 0.5}}
    assert apply_overrides({}, ["train.lr=0.1", "train.lr=0.2"]) == {"train": {"lr": 0.2}}  # the last one wins
    assert learner_document(None) == {}


@pytest.mark.parametrize(("item", "says"), [
    ("train.lrr=0.1", "unknown field TrainConfig.lrr"),
    ("train.lr=fast", "TrainConfig.lr: 'fast' is invalid"),
    ("model.latent_dim=1.5", "ModelConfig.latent_dim: 1.5 is invalid"),
    ("optim.lr=0.1", "unknown section 'optim'"),
    ("lr=0.1", "expected SECTION.FIELD=VALUE"),
    ("train.lr=[", "not valid YAML"),
])
def test_a_bad_override_names_itself_and_the_rule(item: str, says: str) -> None:
    with pytest.raises(ConfigError, match="override") as info:
        apply_overrides({}, [item])
    assert item in str(info.value) and says in str(info.value)


def test_the_commands_refuse_a_bad_override_in_one_line_before_writing(tmp_path: Path, capsys) -> None:
    run = tmp_path / "run"
    assert main(["teach", "--no-video", "train.lrr=0.1", "--out", str(run)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "override 'train.lrr=0.1'" in err[0] and "TrainConfig.lrr" in err[0]
    assert not run.exists()
    assert main(["train", "data.npz", "--strategy", "class-specific", "--out", str(run), "model.latent_dim=0"]) == 2
    assert "ModelConfig.latent_dim: 0 is invalid" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:  # a command without learner settings takes none
        main(["replay", "m.npz", "train.lr=0.1"])
    assert exit_info.value.code == 2 and "replay takes no SECTION.FIELD=VALUE" in capsys.readouterr().err


def test_teach_runs_with_the_overrides_and_stores_them(icdl_dir: Path, tmp_path: Path) -> None:
    config = tmp_path / "learner.yaml"
    config.write_text("train: {lr: 0.01, beta: 0.002}\n")
    run = tmp_path / "run"
    assert main(["teach", "--data", str(icdl_dir), "--classes", "fly", "model.latent_dim=6", "--max-demos", "1",
                 "--consecutive", "1", "--samples", "8", "-k", "0", "--no-video", "--config", str(config),
                 "train.lr=0.004", "--out", str(run)]) == 0
    stored = json.loads((run / "run_config.json").read_text())["learner"]
    assert stored == {"model": {"latent_dim": 6}, "train": {"lr": 0.004, "beta": 0.002}}
    learner = json.loads((run / "report.json").read_text())["learner"]
    assert learner["model"]["latent_dim"] == 6 and learner["train"]["lr"] == 0.004
    assert main(["teach", "--resume", str(run), "train.lr=0.1"]) == 2  # a resumed run keeps its settings
