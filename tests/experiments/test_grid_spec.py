"""Grid specs: expansion into trials, content-addressed ids, validation errors naming file, field and value."""

from __future__ import annotations

from pathlib import Path

import pytest

from experiments.cli import main
from experiments.errors import ExperimentError
from experiments.grid.spec import load_grid_spec
from experiments.reproduce.run import DEFAULT_CONFIG, load_reproduce_config
from vae.config import ConfigError, resolve

CONFIGS = Path(__file__).resolve().parents[2] / "experiments" / "configs"


def _spec(tmp_path: Path, text: str) -> Path:
    (tmp_path / "motions.npz").write_bytes(b"")  # only its existence matters to the spec
    path = tmp_path / "grid.yaml"
    path.write_text("data: motions.npz\n" + text)
    return path


def test_shipped_grids_expand_to_valid_distinct_trials() -> None:
    small = load_grid_spec(CONFIGS / "grid_small.yaml", data=CONFIGS).trials()
    assert len(small) == 3 * 2  # learning rate x batch size, one seed
    assert len({t.trial_id for t in small}) == len({t.config_key for t in small}) == len(small)
    paper = load_grid_spec(CONFIGS / "grid_paper.yaml", data=CONFIGS).trials()
    assert len(paper) == 2 * 6 * 2 * 3 * 3 * 4 * 4 * 3
    assert {t.params["strategy"] for t in paper} == {"class-specific", "replay-continuous"}
    assert {t.params["train"].get("optimizer", "adam") for t in paper} == {"adam", "sgd", "adabelief"}


def test_ids_hash_parameters_and_defaults_collapse(tmp_path: Path) -> None:
    model, train, _ = resolve("class-specific")
    latent, reps = model.latent_dim, train.repetitions
    a = load_grid_spec(_spec(tmp_path, "base: {classes: [dance]}\ngrid: {train.batch_size: [1, 5]}\n")).trials()
    b = load_grid_spec(_spec(tmp_path, f"base: {{classes: [dance]}}\ngrid: {{model.latent_dim: [{latent}, 3]}}\n")
                       ).trials()
    # batch size 1 and the class-specific latent size are both defaults: the same trial, the same id.
    assert a[0].trial_id == b[0].trial_id
    # sections hold the config as the strategy runs it (every per-strategy default spelled out)
    resolved = {"repetitions": reps, "lr_decay_demos": train.lr_decay_demos, "output_lr_scale": train.output_lr_scale,
                "betas": list(train.betas), "beta": train.beta}
    assert a[0].params["model"] == {"latent_dim": latent} and a[0].params["train"] == resolved
    assert a[1].params["train"] == {"batch_size": 5, **resolved}
    assert b[1].params["model"] == {"latent_dim": 3}
    assert len({a[1].trial_id, b[1].trial_id, a[0].trial_id}) == 3
    # every per-strategy default spelled out (betas, lr decay, output lr, retraining updates) is the unset trial
    b1, b2 = train.betas
    spelled = (f"base: {{classes: [dance], train: {{repetitions: {reps}, lr_decay_demos: {train.lr_decay_demos}, "
               f"output_lr_scale: {train.output_lr_scale}, betas: [{b1}, {b2}]}}, "
               f"replay: {{retrain_repetitions: {reps}}}}}\ngrid: {{train.batch_size: [1]}}\n")
    assert load_grid_spec(_spec(tmp_path, spelled)).trials()[0].trial_id == a[0].trial_id
    # the id does not depend on where in the grid a trial sits
    c = load_grid_spec(_spec(tmp_path, "base: {classes: [dance]}\ngrid: {train.batch_size: [5]}\n")).trials()
    assert c[0].trial_id == a[1].trial_id


def test_union_of_products_deduplicates(tmp_path: Path) -> None:
    text = "seeds: [0, 1]\ngrid:\n  - {model.latent_dim: [8, 12]}\n  - {model.latent_dim: [12, 16]}\n"
    trials = load_grid_spec(_spec(tmp_path, text)).trials()
    assert sorted(t.params["model"]["latent_dim"] for t in trials) == [8, 8, 12, 12, 16, 16]


def test_exponent_floats_read_as_numbers(tmp_path: Path) -> None:
    trials = load_grid_spec(_spec(tmp_path, "grid: {train.lr: [3e-3, 5e-4]}\n")).trials()
    assert [t.params["train"]["lr"] for t in trials] == [0.003, 0.0005]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("level: hard\n", "GridSpec.level: 'hard' is invalid"),
        ("seeds: [0, 0]\n", "GridSpec.seeds: [0, 0] is invalid (must be distinct"),
        ("seeds: [-1]\n", "GridSpec.seeds: [-1]"),
        ("colour: red\n", "unknown field 'colour'"),
        ("grid: {model.latent: [4]}\n", "unknown field ModelConfig.latent"),
        ("grid: {train.optimizer: [adamw]}\n", "TrainConfig.optimizer: 'adamw'"),
        ("grid: {model.heads: [3]}\n", "ModelConfig.heads: 3"),
        ("grid: {depth: [1]}\n", "axis key 'depth'"),
        ("grid: {model.layers: []}\n", "model.layers: [] is invalid (must be a non-empty list"),
        ("grid: {strategy: [greedy]}\n", "TrialSettings.strategy: 'greedy'"),
        ("base: {classes: []}\n", "TrialSettings.classes: []"),
        ("base: {demos: 0}\n", "TrialSettings.demos: 0"),
        ("grid: [1, 2]\n", "grid[0]"),
        ("data: nowhere.npz\n", "field 'data'"),
        ("base: {classes: [../../etc]}\n", "TrialSettings.classes: ['../../etc']"),
        ("base: {classes: [\"wave\\n\"]}\n", "TrialSettings.classes"),
        ("grid: {train.lr: [" + ", ".join(["1e-3"] * 1000) + "], train.batch_size: [" + ", ".join(["1"] * 1000)
         + "]}\n", "1000000 trials exceed the maximum"),
    ],
)
def test_bad_specs_name_file_field_and_value(tmp_path: Path, text: str, expected: str) -> None:
    path = _spec(tmp_path, "")
    path.write_text(("" if text.startswith("data:") else "data: motions.npz\n") + text)
    with pytest.raises((ExperimentError, ConfigError, FileNotFoundError)) as info:
        load_grid_spec(path).trials()
    assert str(path) in str(info.value) and expected in str(info.value)


def test_cli_reports_bad_spec_with_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _spec(tmp_path, "grid: {train.batch_size: [0]}\n")
    assert main(["grid", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "TrainConfig.batch_size: 0" in err and str(path) in err
    assert not (tmp_path / "out").exists()
    assert main(["grid", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "out")]) == 2


def test_shipped_reproduce_config_covers_the_paper() -> None:
    cfg = load_reproduce_config(DEFAULT_CONFIG)
    assert cfg.names == ("table1", "fig4_optimizer", "fig4_latent", "fig5", "fig6")
    spec = cfg.spec("table1", CONFIGS, seeds=3)
    assert [t.params["train"].get("batch_size", 1) for t in spec.trials()] == [1, 1, 1, 5, 5, 5]
    # the shared defaults make Table I's batch-1 run the same trial as Fig. 4's Adam and latent-12 runs
    ids = {name: {t.trial_id for t in cfg.spec(name, CONFIGS, seeds=1).trials()} for name in cfg.names}
    assert ids["table1"] & ids["fig4_optimizer"] & ids["fig4_latent"] & ids["fig5"]


def test_bad_reproduce_config(tmp_path: Path) -> None:
    path = tmp_path / "r.yaml"
    path.write_text("experiments:\n  fig7: {base: {}, grid: {strategy: [naive]}}\n")
    with pytest.raises(ExperimentError, match=r"r\.yaml: field 'experiments\.fig7': Experiment\.name: 'fig7'"):
        load_reproduce_config(path)
    path.write_text("experiments:\n  fig6: {base: {}, grid: {strategy: [naive], seed: [1]}}\n")
    with pytest.raises(ExperimentError, match="exactly one axis"):
        load_reproduce_config(path)


def test_cli_rejects_bad_counts_and_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = str(_spec(tmp_path, ""))
    out = str(tmp_path / "out")
    assert main(["grid", spec, "--workers", "0", "--out", out]) == 2
    assert "workers: 0 must be >= 1" in capsys.readouterr().err
    assert main(["grid", spec, "--address", "auto", "--out", out]) == 2
    assert "needs --backend ray" in capsys.readouterr().err
    data = str(tmp_path / "motions.npz")
    assert main(["reproduce", "--seeds", "0", "--data", data, "--out", out]) == 2
    assert "seeds: 0 must be >= 1" in capsys.readouterr().err
    assert main(["reproduce", "--demos", "0", "--data", data, "--out", out]) == 2
    assert "ReproduceConfig.demos: 0" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
