"""Structure-aware fuzzing: every schema the project reads, fed valid documents with one part made hostile.

For each schema a good document is taken apart: any one value (at any depth) is replaced by a value of another
type, a document nested 100000 deep, an integer of 5000 digits, 1e400, a long string, or deleted; an unknown key or
a key of another type is added. YAML kinds also get alias bombs, tags and mixed key types. Every outcome must be a
result or one error line naming the file (`experiments.cli.EXPECTED_ERRORS`), never a traceback. Alias bombs are
refused at their first anchor (before any expansion: tracemalloc sees under 20 MB), and a damaged pointer never
deletes the complete step of the run.
"""

from __future__ import annotations

import copy
import io
import json
import tracemalloc
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from experiments.cli import EXPECTED_ERRORS, error_line
from experiments.config_io import load_learner_config
from experiments.grid.spec import load_grid_spec
from experiments.run.config import RunConfig
from experiments.run.state import load_state, read_run_config, resume_point, sweep_run_folder
from pepper_sim.demonstrator.spec import SPECS_DIR, load_spec
from pepper_sim.files.motion_file import read_motions
from tests.helpers.checkpoints import rehash, small_checkpoint
from tests.helpers.run_state import run_state
from vae.checkpoint import read_checkpoint
from vae.strategies import make_strategy

FUZZ = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
FUZZ_CHECKPOINT = settings(FUZZ, max_examples=15)  # each reads a whole learner checkpoint
# Placeholders replaced in the written text by what a JSON or YAML dumper cannot produce.
RAW = {"@@DEEP@@": "[" * 100_000 + "]" * 100_000, "@@BIGINT@@": "1" * 5000, "@@INF@@": "1e400",
       "@@NEGINF@@": "-1e400"}
SCALARS = (st.none() | st.booleans() | st.integers(-2**70, 2**70) | st.floats(allow_nan=False) | st.text(max_size=6)
           | st.sampled_from([*RAW, "x" * 100_000, 0, -1, 2**31, [], {}]))
HOSTILE = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=3)
                       | st.dictionaries(st.text(max_size=6), inner, max_size=3), max_leaves=8)
KEYS = st.sampled_from([1, 2.5, True, None, "zz", "unknown_field"])


def _paths(doc: Any, prefix: tuple = ()) -> Iterator[tuple]:
    """Every place in a document (lists: their first three items)."""
    yield prefix
    if isinstance(doc, dict):
        for key, value in doc.items():
            yield from _paths(value, (*prefix, key))
    elif isinstance(doc, list):
        for i, value in enumerate(doc[:3]):
            yield from _paths(value, (*prefix, i))


def _mutants(doc: Any, data: st.DataObject, mixed_keys: bool) -> list[Any]:
    """The document with one value replaced, one deleted, and a key added (of another type where YAML allows)."""
    places = list(_paths(doc))
    out = []
    where = data.draw(st.sampled_from(places))
    out.append(_set(doc, where, data.draw(HOSTILE)))
    deleted = data.draw(st.sampled_from(places[1:]))
    out.append(_set(doc, deleted, None, delete=True))
    mappings = [p for p in places if isinstance(_get(doc, p), dict)]
    at = data.draw(st.sampled_from(mappings))
    key = data.draw(KEYS) if mixed_keys else "unknown_field"
    out.append(_set(doc, (*at, key), data.draw(HOSTILE)))
    return out


def _get(doc: Any, path: tuple) -> Any:
    for key in path:
        doc = doc[key]
    return doc


def _set(doc: Any, path: tuple, value: Any, delete: bool = False) -> Any:
    if not path:
        return value
    doc = copy.deepcopy(doc)
    parent = _get(doc, path[:-1])
    if delete:
        del parent[path[-1]]
    else:
        parent[path[-1]] = value
    return doc


def _raw(text: str) -> str:
    for marker, raw in RAW.items():
        text = text.replace(f'"{marker}"', raw).replace(f"'{marker}'", raw)
    return text


def _json(doc: Any) -> bytes:
    return _raw(json.dumps(doc)).encode()


def _yaml(doc: Any) -> bytes:
    return _raw(yaml.safe_dump(doc, sort_keys=False, width=10**6)).encode()


def _outcome(read: Callable[[Path], object], path: Path) -> None:
    """A result, or one error line naming the file; anything else propagates (a traceback fails the test)."""
    try:
        read(path)
    except EXPECTED_ERRORS as exc:
        line = error_line(exc)
        assert "\n" not in line and len(line) < 1000, line
        assert path.name in line or str(path.parent) in line, line


def _feed(path: Path, inputs: list[bytes], read: Callable[[Path], object]) -> None:
    for text in inputs:
        path.write_bytes(text)
        _outcome(read, path)


def _bomb(levels: int = 9) -> bytes:
    """A 'billion laughs' document: 9 levels of 9 aliases, about 430 bytes, 387 million strings expanded."""
    lines = ['a0: &a0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    lines += [f"a{i}: &a{i} [" + ",".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels)]
    return ("\n".join(lines) + "\n").encode()


YAML_KINDS = {
    "learner": (load_learner_config, {"model": {"latent_dim": 8, "d_model": 16}, "train": {"lr": 0.001},
                                      "replay": {"replay_ratio": 2.0}}),
    "grid": (lambda p: load_grid_spec(p).trials(),
             {"data": "m.npz", "seeds": [0, 1], "base": {"strategy": "class-specific", "classes": ["dance"]},
              "grid": {"train.lr": [0.001, 0.002], "model.layers": [1]}}),
    "class_spec": (load_spec, yaml.safe_load((SPECS_DIR / "wave.yaml").read_text())),
}


@pytest.mark.parametrize("kind", YAML_KINDS)
def test_yaml_alias_bombs_tags_and_mixed_keys_are_one_line(tmp_path: Path, kind: str) -> None:
    read, _ = YAML_KINDS[kind]
    (tmp_path / "m.npz").write_bytes(b"")
    path = tmp_path / f"{kind}.yaml"
    for text in (_bomb(), b"model: &m {d_model: 16}\ntrain: *m\n", b"1: a\nzz: b\n", b"model: {1: a, zz: b}\n",
                 b"x: !!python/object/apply:os.system [echo]\n", b"[" * 100_000, b"a: 1\na: 2\n"):
        path.write_bytes(text)
        tracemalloc.start()
        try:
            with pytest.raises(EXPECTED_ERRORS) as info:
                read(path)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        line = error_line(info.value)
        assert str(path) in line and "line " in line and "\n" not in line, line
        assert peak < 20 * 1024 * 1024, (text[:40], peak)


@pytest.mark.parametrize("kind", YAML_KINDS)
@FUZZ
@given(data=st.data())
def test_yaml_documents(tmp_path: Path, data: st.DataObject, kind: str) -> None:
    read, good = YAML_KINDS[kind]
    (tmp_path / "m.npz").write_bytes(b"")
    path = tmp_path / f"{kind}.yaml"
    path.write_bytes(_yaml(good))
    read(path)  # the good document itself is accepted
    _feed(path, [_yaml(doc) for doc in _mutants(good, data, mixed_keys=True)], read)


def _run_folder(root: Path) -> Path:
    """A run folder with one complete step (step_0002) and its pointer."""
    run = root / "run"
    step = run / "checkpoint" / "step_0002"
    (step / "learner").mkdir(parents=True, exist_ok=True)
    (step / "learner" / "manifest.json").write_text("{}")
    (step / "run_state.json").write_text(json.dumps(run_state(2).to_dict()))
    (run / "checkpoint" / "latest.json").write_text('{"step": 2, "dir": "step_0002"}')
    (run / "run_config.json").write_text(json.dumps(RunConfig().to_dict()))
    return run


RUN_FILES = {
    "run_config": ("run_config.json", RunConfig().to_dict(), lambda p: read_run_config(p.parent)),
    "run_state": ("checkpoint/step_0002/run_state.json", run_state(2).to_dict(), lambda p: load_state(p.parent)),
}


@pytest.mark.parametrize("kind", RUN_FILES)
@FUZZ
@given(data=st.data())
def test_run_folder_json(tmp_path: Path, data: st.DataObject, kind: str) -> None:
    name, good, read = RUN_FILES[kind]
    path = _run_folder(tmp_path) / name
    read(path)
    _feed(path, [_json(doc) for doc in _mutants(good, data, mixed_keys=False)], read)


@FUZZ
@given(data=st.data(), noise=st.binary(max_size=64))
def test_a_damaged_pointer_never_deletes_the_complete_step(tmp_path: Path, data: st.DataObject,
                                                           noise: bytes) -> None:
    good = {"step": 2, "dir": "step_0002"}
    inputs = [_json(doc) for doc in _mutants(good, data, mixed_keys=False)]
    inputs += [noise, b'{"step": 1, "dir": "step_0001"}', b'{"step": 3, "dir": "step_0003"}', b"",
               b'{"step": 2, "dir": "../step_0002"}']
    for text in inputs:
        run = _run_folder(tmp_path)
        (run / "checkpoint" / "step_0001").mkdir(exist_ok=True)  # an older step a killed writer left
        pointer = run / "checkpoint" / "latest.json"
        pointer.write_bytes(text)
        keep = resume_point(run)
        assert keep == run / "checkpoint" / "step_0002", text  # valid, or fallen back to the newest complete step
        sweep_run_folder(run, keep)
        assert sorted(p.name for p in (run / "checkpoint").iterdir()) == ["latest.json", "step_0002"]
        assert load_state(keep).step == 2


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return small_checkpoint(tmp_path_factory.mktemp("ckpt") / "step")


@pytest.mark.parametrize("name", ["config.json", "state.json", "manifest.json"])
@FUZZ_CHECKPOINT
@given(data=st.data())
def test_learner_checkpoint_json(tmp_path: Path, checkpoint: Path, data: st.DataObject, name: str) -> None:
    good = json.loads((checkpoint / name).read_text())
    folder = tmp_path / "step"
    folder.mkdir(exist_ok=True)
    for text in [_json(doc) for doc in _mutants(good, data, mixed_keys=False)]:
        for f in checkpoint.iterdir():
            (folder / f.name).write_bytes(f.read_bytes())
        (folder / name).write_bytes(text)
        if name != "manifest.json":
            rehash(folder)  # so that the mutated file reaches its parser, not only the checksum check
        _outcome(lambda p: read_checkpoint(p.parent, make_strategy), folder / name)


def _npz(header: str, body: bytes = b"") -> bytes:
    """A motion file whose ``angles_deg`` member has the .npy header text ``header``."""
    text = header.encode("latin1", "replace")
    wide = len(text) > 60_000  # .npy version 2.0: a 4-byte header length
    text += b" " * (-(len(text) + (13 if wide else 11)) % 64) + b"\n"
    magic = b"\x93NUMPY\x02\x00" if wide else b"\x93NUMPY\x01\x00"
    member = magic + len(text).to_bytes(4 if wide else 2, "little") + text + body
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("angles_deg.npy", member)
    return out.getvalue()


HEADER_VALUES = st.one_of(HOSTILE, st.sampled_from(["<f4", "|O", "<U100000", (100000, 1000, 4), (-1, 3, 4),
                                                     (2**62, 2**62, 4), ("a",), (1.5, 2, 4)]))


@FUZZ
@given(descr=HEADER_VALUES, shape=HEADER_VALUES, fortran=HEADER_VALUES, cut=st.integers(0, 80))
def test_motion_file_headers(tmp_path: Path, descr: Any, shape: Any, fortran: Any, cut: int) -> None:
    path = tmp_path / "m.npz"
    header = repr({"descr": descr, "fortran_order": fortran, "shape": shape})
    good = repr({"descr": "<f4", "fortran_order": False, "shape": (2, 3, 4)})
    _feed(path, [_npz(header), _npz(good[:cut]), _npz(good, np.zeros(24, np.float32).tobytes()[:cut])],
          read_motions)
