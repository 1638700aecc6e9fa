"""The restricted unpickler: real dataset arrays load, crafted pickles are refused before anything runs."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pepper_sim.errors import PepperSimError
from pepper_sim.files.safe_pickle import PickleError, load_array_pickle, loads_array


class _Payload:
    """Pickles to a call of os.system that creates ``marker``."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[object, tuple[str]]:
        return os.system, (f"touch {self.marker}",)


def test_dataset_pickle_loads_as_float_array(icdl_dir: Path) -> None:
    a = load_array_pickle(icdl_dir / "traindata" / "wave_0" / "poses.pkl")
    assert a.dtype == np.float64 and a.ndim == 2 and a.shape[1] == 8 and 27 <= a.shape[0] <= 33
    assert set(np.unique(a[:, 4:])) <= {0.0, 100.0}


@pytest.mark.parametrize("protocol", [3, 4, 5])
def test_numpy_arrays_round_trip(protocol: int) -> None:
    a = np.arange(24, dtype=np.float32).reshape(3, 8)
    b = loads_array(pickle.dumps(a, protocol=protocol))
    assert b.dtype == a.dtype and np.array_equal(a, b)


def test_os_system_payload_is_refused_and_nothing_runs(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    path = tmp_path / "poses.pkl"
    path.write_bytes(pickle.dumps(_Payload(marker)))
    # The payload is live: a plain unpickler in a child process does create the marker ...
    live = tmp_path / "live"
    code = f"import pickle; pickle.loads({pickle.dumps(_Payload(live))!r})"
    subprocess.run([sys.executable, "-c", code], check=True)
    assert live.exists()
    # ... while the restricted one refuses it, names the file and the global, and runs nothing.
    with pytest.raises(PickleError, match="refused global") as err:
        load_array_pickle(path)
    assert str(path) in str(err.value) and "system" in str(err.value)
    assert not marker.exists()


@pytest.mark.parametrize("obj", [eval, np.load, getattr])
def test_other_globals_are_refused(tmp_path: Path, obj: object) -> None:
    path = tmp_path / "x.pkl"
    path.write_bytes(pickle.dumps(obj))
    with pytest.raises(PickleError, match=f"refused global .*{getattr(obj, '__name__', '')}"):
        load_array_pickle(path)


def test_truncated_pickle_is_a_clear_error(tmp_path: Path) -> None:
    data = pickle.dumps(np.zeros((30, 8)))
    path = tmp_path / "cut.pkl"
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(PickleError, match="truncated or corrupt") as err:
        load_array_pickle(path)
    assert str(path) in str(err.value)


@pytest.mark.parametrize("obj", [[1, 2, 3], {"a": 1}, np.array(["x", None], dtype=object)])
def test_non_array_or_object_content_is_refused(obj: object) -> None:
    with pytest.raises(PickleError, match=r"mem\.pkl: (pickle holds .*, expected a numpy array|.*object arrays)"):
        loads_array(pickle.dumps(obj), "mem.pkl")


def test_missing_and_oversized_files(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        load_array_pickle(tmp_path / "absent.pkl")
    big = tmp_path / "big.pkl"
    with big.open("wb") as f:
        f.truncate(17 * 1024 * 1024)
    with pytest.raises(PepperSimError, match="bytes"):
        load_array_pickle(big)


@pytest.mark.parametrize("protocol", [0, 1, 2, 3, 4, 5])
def test_every_pickle_protocol_of_an_array_loads(protocol: int) -> None:
    # Protocols 0-2 rebuild the raw bytes through _codecs.encode(str, 'latin1'), allowed in that form only.
    a = np.arange(12.0).reshape(3, 4) - 5.5
    np.testing.assert_array_equal(loads_array(pickle.dumps(a, protocol=protocol), "any.pkl"), a)


def test_codecs_encode_is_honoured_only_for_latin1_text() -> None:
    crafted = b"c_codecs\nencode\n(Vabc\nVutf-7\ntR."  # _codecs.encode('abc', 'utf-7')
    with pytest.raises(PickleError, match="latin1"):
        loads_array(crafted, "crafted.pkl")


def test_only_regular_files_are_read(tmp_path: Path) -> None:
    fifo = tmp_path / "fifo.pkl"
    os.mkfifo(fifo)
    zero = tmp_path / "zero.pkl"
    zero.symlink_to("/dev/zero")
    (tmp_path / "dir.pkl").mkdir()
    for path in (fifo, zero, tmp_path / "dir.pkl"):
        with pytest.raises(PepperSimError, match="not a regular file"):
            load_array_pickle(path)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=300), st.integers(0, 2000))
def test_corrupted_bytes_give_a_pickle_error_or_an_array(noise: bytes, cut: int) -> None:
    good = pickle.dumps(np.arange(16.0).reshape(2, 8))
    for data in (noise, good[:cut] + noise, good[: len(good) // 2] + noise + good[len(good) // 2:]):
        try:
            out = loads_array(data, "fuzz.pkl")
        except PickleError as exc:
            assert "fuzz.pkl" in str(exc)
        else:
            assert isinstance(out, np.ndarray) and not out.dtype.hasobject
