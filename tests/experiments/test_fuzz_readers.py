"""Every reader of untrusted files, fed random and mutated bytes, gives a result or one error line; never a traceback.

"One error line" is what the CLI prints for an expected failure (`experiments.cli.EXPECTED_ERRORS`): the
exception must be one of those, and its line must name the file.
"""

from __future__ import annotations

import json
import pickle
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from experiments.cli import EXPECTED_ERRORS, error_line
from experiments.config_io import load_learner_config
from experiments.grid.spec import load_grid_spec
from experiments.run.state import latest_step_dir, load_state
from pepper_sim.files.importers import load_openpose
from pepper_sim.files.safe_pickle import load_array_pickle
from tests.helpers.checkpoints import rehash, small_checkpoint
from tests.helpers.run_state import run_state
from vae.checkpoint import read_checkpoint
from vae.strategies import make_strategy

FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
JSON_VALUES = st.recursive(st.none() | st.booleans() | st.integers(-10**20, 10**20) | st.floats(allow_nan=False)
                           | st.text(max_size=8), lambda inner: st.lists(inner, max_size=4)
                           | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=12)


def _mutations(good: bytes, noise: bytes, cut: int) -> list[bytes]:
    """Truncated, overwritten in the middle, and pure noise."""
    mid = len(good) // 2
    return [good[:cut], good[:mid] + noise + good[mid + len(noise):], noise]


def _feed(path: Path, inputs: list[bytes], read: Callable[[Path], object]) -> None:
    """Write each input to ``path`` and read it back: a result or one error line naming the file."""
    for data in inputs:
        path.write_bytes(data)
        _outcome(read, path)


def _outcome(read: Callable[[Path], object], path: Path) -> None:
    try:
        read(path)
    except EXPECTED_ERRORS as exc:
        line = error_line(exc)
        assert "\n" not in line
        assert path.name in line or str(path.parent) in line, line
    # anything else propagates: a traceback fails the test


@FUZZ
@given(noise=st.binary(max_size=200), cut=st.integers(0, 400))
def test_icdl_pickle(tmp_path: Path, noise: bytes, cut: int) -> None:
    _feed(tmp_path / "poses.pkl", _mutations(pickle.dumps(np.arange(80.0).reshape(10, 8), protocol=2), noise, cut),
          load_array_pickle)


def _frame(doc: object) -> bytes:
    return json.dumps(doc).encode()


GOOD_FRAME = {"people": [{"pose_keypoints_2d": [float(i % 7) * 10 + 1 for i in range(54)]}]}


@FUZZ
@given(noise=st.binary(max_size=200), cut=st.integers(0, 600), doc=JSON_VALUES)
def test_openpose_json(tmp_path: Path, noise: bytes, cut: int, doc: object) -> None:
    seq = tmp_path / "wave_0"
    seq.mkdir(exist_ok=True)
    for data in [*_mutations(_frame(GOOD_FRAME), noise, cut), _frame(doc), _frame({"people": [doc]}),
                 b"[" * 10_000]:
        (seq / "frame_0.json").write_bytes(data)
        _outcome(lambda p: load_openpose(p.parent), seq / "frame_0.json")


def _yaml_docs(doc: object) -> list[bytes]:
    return [yaml.safe_dump(doc).encode(), yaml.safe_dump({"model": doc, "train": doc}).encode()]


@pytest.mark.parametrize("data", [b"[" * 5000, b"model: {d_model: 4e9}\n", b"model: {layers: 1e8}\n",
                                  b"train: {batch_size: 1e12}\n", b"model: !!python/object:os.system {}\n"],
                         ids=["deep", "d_model", "layers", "batch", "python-tag"])
def test_learner_yaml_extremes(tmp_path: Path, data: bytes) -> None:
    path = tmp_path / "learner.yaml"
    path.write_bytes(data)
    _outcome(load_learner_config, path)


@FUZZ
@given(noise=st.binary(max_size=200), cut=st.integers(0, 300), doc=JSON_VALUES)
def test_learner_yaml(tmp_path: Path, noise: bytes, cut: int, doc: object) -> None:
    path = tmp_path / "learner.yaml"
    good = b"model:\n  latent_dim: 8\ntrain:\n  lr: 1e-3\nreplay:\n  replay_ratio: 2.0\n"
    path.write_bytes(good)
    assert load_learner_config(path)["model"].latent_dim == 8
    _feed(path, [*_mutations(good, noise, cut), *_yaml_docs(doc)], load_learner_config)


@FUZZ
@given(noise=st.binary(max_size=200), cut=st.integers(0, 300), doc=JSON_VALUES)
def test_grid_spec(tmp_path: Path, noise: bytes, cut: int, doc: object) -> None:
    path = tmp_path / "grid.yaml"
    data_file = tmp_path / "m.npz"
    data_file.write_bytes(b"")
    good = (b"data: m.npz\nseeds: [0]\nbase: {strategy: class-specific, classes: [dance]}\n"
            b"grid: {train.lr: [1e-3, 2e-3]}\n")
    docs = [yaml.safe_dump({"data": "m.npz", "seeds": [0], "grid": doc}).encode(),
            yaml.safe_dump({"data": "m.npz", "base": doc}).encode()]
    path.write_bytes(good)
    assert len(load_grid_spec(path).trials()) == 2
    _feed(path, [*_mutations(good, noise, cut), *docs], lambda p: load_grid_spec(p).trials())


@FUZZ
@given(noise=st.binary(max_size=200), cut=st.integers(0, 900), doc=JSON_VALUES, joint=JSON_VALUES)
def test_class_spec(tmp_path: Path, noise: bytes, cut: int, doc: object, joint: object) -> None:
    from pepper_sim.demonstrator.spec import SPECS_DIR, load_spec

    path = tmp_path / "mine.yaml"
    good = (SPECS_DIR / "wave.yaml").read_bytes()
    wave = yaml.safe_load(good)
    docs = [yaml.safe_dump(doc).encode(), yaml.safe_dump({**wave, "joints": {**wave["joints"], "LElbowRoll": joint}})
            .encode(), yaml.safe_dump({**wave, "styles": doc}).encode(), yaml.safe_dump({**wave, "forearm": doc})
            .encode(), yaml.safe_dump({**wave, "hand_open": doc, "frames": joint}).encode()]
    _feed(path, [*_mutations(good, noise, cut), *docs], load_spec)


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return small_checkpoint(tmp_path_factory.mktemp("ckpt") / "step")


@FUZZ
@given(name=st.sampled_from(["config.json", "state.json", "manifest.json", "model.safetensors",
                             "optimizer.safetensors"]),
       noise=st.binary(max_size=200), cut=st.integers(0, 2000), doc=JSON_VALUES, resign=st.booleans())
def test_checkpoint_files(tmp_path: Path, checkpoint: Path, name: str, noise: bytes, cut: int, doc: object,
                          resign: bool) -> None:
    folder = tmp_path / "step"
    good = (checkpoint / name).read_bytes()
    for data in [*_mutations(good, noise, cut), _frame(doc)]:
        if folder.exists():
            for f in folder.iterdir():
                f.unlink()
        else:
            folder.mkdir()
        for f in checkpoint.iterdir():
            (folder / f.name).write_bytes(f.read_bytes())
        (folder / name).write_bytes(data)
        if resign and name != "manifest.json":
            rehash(folder)
        _outcome(lambda p: read_checkpoint(p.parent, make_strategy), folder / name)


@FUZZ
@given(noise=st.binary(max_size=200), cut=st.integers(0, 400), doc=JSON_VALUES)
def test_teach_state_and_pointer(tmp_path: Path, noise: bytes, cut: int, doc: object) -> None:
    step = tmp_path / "checkpoint" / "step_0001"
    step.mkdir(parents=True, exist_ok=True)
    good_state = json.dumps(run_state(1).to_dict()).encode()
    good_pointer = b'{"step": 1, "dir": "step_0001"}'
    for data in [*_mutations(good_state, noise, cut), _frame(doc), _frame({**json.loads(good_state), "motors": doc}),
                 _frame({**json.loads(good_state), "step": doc})]:
        (step / "run_state.json").write_bytes(data)
        _outcome(load_state, step / "run_state.json")
    for data in [*_mutations(good_pointer, noise, cut), _frame(doc), _frame({"step": 1, "dir": doc})]:
        (tmp_path / "checkpoint" / "latest.json").write_bytes(data)
        _outcome(lambda p: latest_step_dir(p.parents[1]), tmp_path / "checkpoint" / "latest.json")


@pytest.mark.parametrize("line", ["model: {d_model: 4000000000}", "model: {layers: 100000000}",
                                  "train: {batch_size: 1000000000000}"])
def test_oversized_learner_settings_are_one_error(tmp_path: Path, line: str) -> None:
    path = tmp_path / "learner.yaml"
    path.write_text(line + "\n")
    with pytest.raises(EXPECTED_ERRORS, match=r"must be an integer in 1\.\.") as info:
        load_learner_config(path)
    assert str(path) in error_line(info.value)


def test_a_long_curriculums_run_state_loads_and_a_bigger_one_is_one_error(tmp_path: Path) -> None:
    """The run state grows with the curve: one of several thousand rows (more than other text files may hold) is
    read back whole; one beyond the run state's own bound is refused in one error naming the file."""
    from experiments.run.state import STATE_BYTES
    from pepper_sim.files.bounded_read import MAX_TEXT_BYTES

    path = tmp_path / "run_state.json"
    state = run_state(8000)
    path.write_text(json.dumps(state.to_dict()))
    assert MAX_TEXT_BYTES < path.stat().st_size < STATE_BYTES
    assert len(load_state(tmp_path).curve) == 8000
    with path.open("a") as f:
        f.write(" " * (STATE_BYTES - path.stat().st_size + 1))
    with pytest.raises(EXPECTED_ERRORS, match="more than") as info:
        load_state(tmp_path)
    assert str(path) in error_line(info.value)
