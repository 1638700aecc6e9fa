"""Motion files: labels follow one rule, reads are bounded before decompressing, bad bytes give one error."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from experiments.cli import main
from pepper_sim.errors import PepperSimError
from pepper_sim.files.atomic_io import path_inside
from pepper_sim.files.importers import parse_folder_name
from pepper_sim.files.labels import check_label, is_label
from pepper_sim.files.motion_file import MAX_ARRAY_BYTES, MotionFileError, Motions, read_motions, write_motions


def _motions(labels: list[str], fps: float = 10.0) -> Motions:
    return Motions.from_sequences([np.full((5, 4), 30.0)] * len(labels), labels, fps=fps)


@pytest.mark.parametrize("label", ["wave", "high-five", "arm_swing2", "a" * 32])
def test_good_labels_pass_the_rule(label: str) -> None:
    assert is_label(label) and check_label(label, "x") == label


@pytest.mark.parametrize("label", ["../../PWNV", "wave_1\n", "wave_١", "Wave", "", "a" * 33, "1wave", "wave/x",
                                   "wave x", 3])
def test_bad_labels_are_refused_everywhere(label: object, tmp_path: Path) -> None:
    with pytest.raises(PepperSimError, match="not a valid label"):
        check_label(label, "spec.yaml")
    if isinstance(label, str) and label:
        with pytest.raises(MotionFileError, match=r"field 'labels'.*not a valid label"):
            _motions([label])


@pytest.mark.parametrize("name", ["wave_1\n", "wave_١", "Wave_1", "wave_1 "])
def test_folder_names_with_foreign_characters_have_no_label(name: str) -> None:
    with pytest.raises(PepperSimError, match="no label"):
        parse_folder_name(Path(name))


@pytest.mark.parametrize("fps", [1e-4, 0.5, 101.0, float("inf"), float("nan")])
def test_fps_outside_its_range_is_refused(fps: float) -> None:
    with pytest.raises(MotionFileError, match="field 'fps'"):
        _motions(["wave"], fps=fps)


def _npz(members: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return buf.getvalue()


def _npy(array: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, array)
    return buf.getvalue()


def _good_members() -> dict[str, bytes]:
    m = _motions(["wave", "fly"])
    return {"angles_deg.npy": _npy(m.angles_deg), "lengths.npy": _npy(m.lengths), "labels.npy": _npy(m.labels),
            "fps.npy": _npy(np.float64(10.0))}


def test_a_zero_bomb_member_is_refused_unread(tmp_path: Path) -> None:
    members = _good_members()
    members["extra.npy"] = b"\0" * (64 * 1024 * 1024)  # compresses to about 64 kB
    path = tmp_path / "bomb.npz"
    path.write_bytes(_npz(members))
    assert path.stat().st_size < 1024 * 1024
    with pytest.raises(MotionFileError, match=r"member 'extra\.npy': unknown or repeated field"):
        read_motions(path)


def test_a_member_flagged_encrypted_is_one_error(tmp_path: Path) -> None:
    data = bytearray(_npz(_good_members()))
    # set the "encrypted" bit (general purpose flag bit 0) of the first member in the central directory
    central = data.index(b"PK\x01\x02")
    data[central + 8] |= 0x1
    path = tmp_path / "locked.npz"
    path.write_bytes(bytes(data))
    with pytest.raises(MotionFileError, match=r"member 'angles_deg\.npy': encrypted"):
        read_motions(path)


def test_a_header_claiming_a_huge_array_is_refused_before_reading(tmp_path: Path) -> None:
    members = _good_members()
    path = tmp_path / "huge.npz"
    for shape, error in (((4000, 1000, 4), "disagrees with its header"), ((10**6, 1000, 4), "exceeds the maximum")):
        header = io.BytesIO()
        np.lib.format.write_array_header_1_0(header, {"descr": "<f4", "fortran_order": False, "shape": shape})
        members["angles_deg.npy"] = header.getvalue()  # a header only: tens of MB or more claimed, none stored
        path.write_bytes(_npz(members))
        with pytest.raises(MotionFileError, match=f"field 'angles_deg'.*{error}"):
            read_motions(path)
    assert MAX_ARRAY_BYTES < 10**6 * 1000 * 16


def test_a_member_whose_header_breaks_the_schema_is_refused(tmp_path: Path) -> None:
    members = _good_members()
    members["labels.npy"] = _npy(np.array([1.5, 2.5]))
    path = tmp_path / "schema.npz"
    path.write_bytes(_npz(members))
    with pytest.raises(MotionFileError, match=r"field 'labels'.*does not fit the schema"):
        read_motions(path)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.integers(0, 4000), noise=st.binary(max_size=64), where=st.integers(0, 4000))
def test_mutated_motion_files_give_a_result_or_one_error(tmp_path: Path, cut: int, noise: bytes, where: int) -> None:
    good = tmp_path / "good.npz"
    write_motions(good, _motions(["wave", "fly", "dance"]))
    data = good.read_bytes()
    path = tmp_path / "mutated.npz"
    for mutated in (data[:cut], data[:where] + noise + data[where + len(noise):], noise):
        path.write_bytes(mutated)
        try:
            m = read_motions(path)
        except MotionFileError as exc:
            assert str(path) in str(exc) and "\n" not in str(exc)
        else:
            assert len(m) == 3


def test_paths_built_from_data_stay_inside_their_folder(tmp_path: Path) -> None:
    assert path_inside(tmp_path, "videos/wave.mp4") == tmp_path.resolve() / "videos" / "wave.mp4"
    for escape in ("../PWNV.mp4", "videos/../../PWNV.mp4", "/etc/passwd", "."):
        with pytest.raises(ValueError, match="leaves the folder"):
            path_inside(tmp_path, escape)


def test_a_traversing_label_is_refused_before_anything_is_written(tmp_path: Path, capsys) -> None:
    run = tmp_path / "a" / "b" / "run"
    assert main(["teach", "--classes", "../../PWNV", "--out", str(run), "--quiet"]) == 2
    assert "RunConfig.classes" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not list(tmp_path.rglob("PWNV*"))


def _zeros_file(path, n: int, t: int) -> None:
    """A valid motion file of ``n`` one-frame sequences padded to ``t`` frames of zeros (deflate: about 1000:1)."""
    angles = np.zeros((n, t, 4), np.float32)
    np.savez_compressed(path, angles_deg=angles, lengths=np.ones(n, np.int64), labels=np.full(n, "wave"),
                        fps=np.float64(10.0))


def test_a_header_bomb_is_refused_from_the_zip_directory_before_decompressing(tmp_path, monkeypatch) -> None:
    import pepper_sim.files.motion_file as motion_file

    path = tmp_path / "bomb.npz"
    _zeros_file(path, 2000, 100)  # 3.2 MB of arrays in a file of a few kB
    assert path.stat().st_size < 100_000
    monkeypatch.setattr(motion_file, "MAX_ARRAY_BYTES", 1024 * 1024)
    with pytest.raises(MotionFileError, match=r"bomb\.npz: members declare \d+ bytes, more than the 1048576"):
        read_motions(path)


def test_write_motions_refuses_what_read_motions_refuses(tmp_path, monkeypatch) -> None:
    import pepper_sim.files.motion_file as motion_file

    path = tmp_path / "big.npz"
    _zeros_file(path, 2000, 100)
    motions = read_motions(path)
    monkeypatch.setattr(motion_file, "MAX_ARRAY_BYTES", 1024 * 1024)
    with pytest.raises(MotionFileError, match=r"out\.npz: arrays of \d+ bytes exceed the 1048576"):
        write_motions(tmp_path / "out.npz", motions)
    assert not (tmp_path / "out.npz").exists()
    with pytest.raises(MotionFileError, match="more than the 1048576"):
        read_motions(path)


@pytest.mark.parametrize("header", ["{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4)",
                                    "{'descr': '<f4', 'fortran_order': False, 'shape': (2**70, 1, 4)}",
                                    "{'descr': '<f4', 'fortran_order': False, 'shape': (-2, 3, 4)}"])
def test_damaged_npy_headers_are_one_error_naming_the_file(tmp_path, header) -> None:
    text = header.encode() + b" " * (-(len(header) + 11) % 64) + b"\n"
    path = tmp_path / "damaged.npz"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("angles_deg.npy", b"\x93NUMPY\x01\x00" + len(text).to_bytes(2, "little") + text)
    with pytest.raises(MotionFileError, match=r"damaged\.npz: "):
        read_motions(path)
