"""The canonical motion file: an ``.npz`` of zero-padded planar arm-angle sequences.

Fields (N sequences, T = longest length):

- ``angles_deg`` float32 (N, T, 4): LShoulderRoll, LElbowRoll, RShoulderRoll, RElbowRoll in
  degrees (the ICDL 2022 planar convention), zero after each sequence's length;
- ``lengths`` int64 (N,): valid frames per sequence, 1..T;
- ``labels`` str (N,): class label of each sequence;
- ``fps`` float: frame rate (the paper's camera: 10 fps);
- optional ``arm_up`` bool (N, T, 2): (left, right) wrist above elbow;
- optional ``hand_open`` bool (N, T, 2): (left, right) hand open;
- optional ``split`` str (N,): ``train`` or ``test``;
- optional ``representation`` str: ``dataset`` (absent: the ICDL 2022 columns) or ``frontal`` (full-circle
  shoulders and signed elbows, `pepper_sim.files.pose_angles`).

Reading and writing validate every field; errors name the file, the field and the value.
Files are written atomically (temporary file, then rename). Reading never unpickles and is bounded: every
member's ``.npy`` header is checked against the schema and the size caps before its data is decompressed.
"""

from __future__ import annotations

import math
import os
import tokenize
import zipfile
import zlib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from pepper_sim.errors import PepperSimError
from pepper_sim.files.atomic_io import atomic_write
from pepper_sim.files.labels import LABEL_RULE, is_label
from pepper_sim.files.pose_angles import DEFAULT_REPRESENTATION, REPRESENTATIONS

PLANAR_COLUMNS = ("LShoulderRoll", "LElbowRoll", "RShoulderRoll", "RElbowRoll")
SPLITS = ("train", "test")
MAX_FRAMES = 1000
MAX_SEQUENCES = 100_000
FPS_RANGE = (1.0, 100.0)  # frames per second: at most one frame per 10 ms physics step
FPS = 10.0  # frames per second of a motion unless it says otherwise (the ICDL 2022 data's, the paper's)
_REQUIRED = ("angles_deg", "lengths", "labels", "fps")
_OPTIONAL = ("arm_up", "hand_open", "split")  # and ``representation``, written when not "dataset"


class MotionFileError(PepperSimError):
    """A motion file or motion array is malformed; the message names file, field and value (``read_motions``
    tells it from the reader's own failures, which it wraps)."""


@dataclass(frozen=True)
class Motions:
    """A set of labelled planar arm-angle sequences, zero-padded to a common length."""

    angles_deg: np.ndarray
    lengths: np.ndarray
    labels: np.ndarray
    fps: float = FPS
    arm_up: np.ndarray | None = None
    hand_open: np.ndarray | None = None
    split: np.ndarray | None = None
    source: str = field(default="<memory>", compare=False)
    representation: str = DEFAULT_REPRESENTATION  # what angles_deg holds: one of REPRESENTATIONS

    def __post_init__(self) -> None:
        validate(self)

    def __len__(self) -> int:
        return int(self.lengths.shape[0])

    @property
    def classes(self) -> list[str]:
        """Labels in order of first appearance."""
        return list(dict.fromkeys(self.labels.tolist()))

    def sequence(self, i: int) -> np.ndarray:
        """The valid frames (lengths[i], 4) of sequence i."""
        return self.angles_deg[i, : int(self.lengths[i])]

    def select(self, index: np.ndarray | list[int]) -> Motions:
        """A new Motions with the chosen sequences (boolean mask or integer indices), re-padded."""
        idx = np.arange(len(self))[np.asarray(index)]
        if idx.size == 0:
            raise MotionFileError(f"{self.source}: selection is empty")
        t = int(self.lengths[idx].max())

        def take(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a[idx, :t] if a.ndim == 3 else a[idx]

        return replace(
            self,
            angles_deg=self.angles_deg[idx, :t],
            lengths=self.lengths[idx],
            labels=self.labels[idx],
            arm_up=take(self.arm_up),
            hand_open=take(self.hand_open),
            split=take(self.split),
        )

    def where(self, *, label: str | None = None, split: str | None = None) -> Motions:
        """The sequences of one label and/or one split, in file order."""
        mask = np.ones(len(self), dtype=bool)
        if label is not None:
            mask &= self.labels == label
        if split is not None:
            if self.split is None:
                raise MotionFileError(f"{self.source}: field 'split' is absent, cannot select split={split!r}")
            mask &= self.split == split
        if not mask.any():
            raise MotionFileError(f"{self.source}: no sequence with label={label!r} split={split!r}")
        return self.select(mask)

    @classmethod
    def from_sequences(
        cls,
        sequences: list[np.ndarray],
        labels: list[str],
        *,
        fps: float = FPS,
        arm_up: list[np.ndarray] | None = None,
        hand_open: list[np.ndarray] | None = None,
        split: list[str] | None = None,
        source: str = "<memory>",
        representation: str = DEFAULT_REPRESENTATION,
    ) -> Motions:
        """Pad variable-length (T_i, 4) sequences (and optional (T_i, 2) flags) into Motions."""
        if not sequences:
            raise MotionFileError(f"{source}: no sequences")
        lengths = np.array([len(s) for s in sequences], dtype=np.int64)
        t = int(lengths.max())

        def pad(items: list[np.ndarray], width: int, dtype: type) -> np.ndarray:
            out = np.zeros((len(items), t, width), dtype=dtype)
            for i, s in enumerate(items):
                out[i, : len(s)] = s
            return out

        return cls(
            angles_deg=pad(sequences, 4, np.float32),
            lengths=lengths,
            labels=np.asarray(labels, dtype=str),
            fps=float(fps),
            arm_up=None if arm_up is None else pad(arm_up, 2, bool),
            hand_open=None if hand_open is None else pad(hand_open, 2, bool),
            split=None if split is None else np.asarray(split, dtype=str),
            source=source,
            representation=representation,
        )

    @staticmethod
    def concatenate(parts: list[Motions]) -> Motions:
        """Join several Motions (same fps) into one, re-padded to the longest sequence."""
        if not parts:
            raise MotionFileError("<memory>: nothing to concatenate")
        fps = {p.fps for p in parts}
        if len(fps) != 1:
            raise MotionFileError(f"{parts[0].source}: field 'fps' differs between parts: {sorted(fps)}")
        kinds = {p.representation for p in parts}
        if len(kinds) != 1:
            raise MotionFileError(f"{parts[0].source}: field 'representation' differs between parts: {sorted(kinds)}")

        def seqs(name: str) -> list[np.ndarray] | None:
            if any(getattr(p, name) is None for p in parts):
                return None
            return [getattr(p, name)[i, : p.lengths[i]] for p in parts for i in range(len(p))]

        splits = None if any(p.split is None for p in parts) else [s for p in parts for s in p.split]
        return Motions.from_sequences(
            seqs("angles_deg"),
            [str(label) for p in parts for label in p.labels],
            fps=fps.pop(),
            arm_up=seqs("arm_up"),
            hand_open=seqs("hand_open"),
            split=splits,
            source=parts[0].source,
            representation=kinds.pop(),
        )


def _fail(source: str, name: str, message: str) -> MotionFileError:
    return MotionFileError(f"{source}: field '{name}': {message}")


def validate(m: Motions) -> None:
    """Check shapes, dtypes, finiteness, lengths and padding; raise MotionFileError naming the field."""
    src = m.source
    a = m.angles_deg
    if not isinstance(a, np.ndarray) or a.dtype != np.float32:
        raise _fail(src, "angles_deg", f"dtype must be float32, got {getattr(a, 'dtype', type(a).__name__)}")
    if a.ndim != 3 or a.shape[2] != 4:
        raise _fail(src, "angles_deg", f"shape must be (N, T, 4), got {a.shape}")
    n, t, _ = a.shape
    if n == 0 or t == 0:
        raise _fail(src, "angles_deg", f"empty: shape {a.shape}")
    if t > MAX_FRAMES:
        raise _fail(src, "angles_deg", f"T={t} exceeds the maximum of {MAX_FRAMES} frames")
    lengths = m.lengths
    if not isinstance(lengths, np.ndarray) or lengths.dtype.kind not in "iu" or lengths.shape != (n,):
        raise _fail(src, "lengths", f"must be an integer array of shape ({n},), got "
                    f"{getattr(lengths, 'dtype', type(lengths).__name__)} {getattr(lengths, 'shape', '')}")
    bad = np.flatnonzero((lengths < 1) | (lengths > t))
    if bad.size:
        raise _fail(src, "lengths", f"value {int(lengths[bad[0]])} at index {int(bad[0])} outside 1..{t}")
    valid = np.arange(t)[None, :] < lengths[:, None]
    finite = np.isfinite(a).all(axis=2)
    if not finite[valid].all():
        i, j = np.argwhere(valid & ~finite)[0]
        raise _fail(src, "angles_deg", f"non-finite value at sequence {i}, frame {j}: {a[i, j].tolist()}")
    if np.any(a[~valid] != 0):
        i, j = np.argwhere(~valid & np.any(a != 0, axis=2))[0]
        raise _fail(src, "angles_deg", f"padding after length {int(lengths[i])} is not zero at sequence {i}, "
                    f"frame {j}")
    labels = m.labels
    if not isinstance(labels, np.ndarray) or labels.dtype.kind != "U" or labels.shape != (n,):
        raise _fail(src, "labels", f"must be a str array of shape ({n},), got "
                    f"{getattr(labels, 'dtype', type(labels).__name__)} {getattr(labels, 'shape', '')}")
    for label in dict.fromkeys(labels.tolist()):
        if not is_label(label):
            index = int(np.flatnonzero(labels == label)[0])
            raise _fail(src, "labels", f"{label!r} at index {index} is not a valid label (ASCII {LABEL_RULE})")
    if not (isinstance(m.fps, float) and FPS_RANGE[0] <= m.fps <= FPS_RANGE[1]):
        raise _fail(src, "fps", f"must be a float in {FPS_RANGE[0]:g}..{FPS_RANGE[1]:g}, got {m.fps!r}")
    for name in ("arm_up", "hand_open"):
        flags = getattr(m, name)
        if flags is None:
            continue
        if not isinstance(flags, np.ndarray) or flags.dtype != bool or flags.shape != (n, t, 2):
            raise _fail(src, name, f"must be bool of shape ({n}, {t}, 2), got "
                        f"{getattr(flags, 'dtype', type(flags).__name__)} {getattr(flags, 'shape', '')}")
    if m.representation not in REPRESENTATIONS:
        raise _fail(src, "representation", f"{m.representation!r} is not one of {list(REPRESENTATIONS)}")
    if m.split is not None:
        s = m.split
        if not isinstance(s, np.ndarray) or s.dtype.kind != "U" or s.shape != (n,):
            raise _fail(src, "split", f"must be a str array of shape ({n},)")
        wrong = [v for v in s.tolist() if v not in SPLITS]
        if wrong:
            raise _fail(src, "split", f"value {wrong[0]!r} is not one of {SPLITS}")


# field -> (dtype kinds allowed, ndim): checked in each member's .npy header before any data is decompressed
_SCHEMA = {"angles_deg": ("f", 3), "lengths": ("iu", 1), "labels": ("U", 1), "fps": ("fiu", 0),
           "arm_up": ("b", 3), "hand_open": ("b", 3), "split": ("U", 1), "representation": ("U", 0)}
MAX_ARRAY_BYTES = 256 * 1024 * 1024  # all members together, uncompressed
_HEADER_BYTES = 64 * 1024  # a member's .npy header (numpy reads at most 10000 bytes of it)
_MAX_STR_CHARS = 64  # labels and splits are short names


def _check_header(src: str, name: str, dtype: np.dtype, shape: tuple[int, ...]) -> int:
    """Check one member's declared dtype and shape against the schema; returns its byte size."""
    kinds, ndim = _SCHEMA[name]
    if (dtype.hasobject or dtype.kind not in kinds or len(shape) != ndim
            or not all(isinstance(d, int) and d >= 0 for d in shape)):
        raise _fail(src, name, f"dtype {dtype} with shape {str(shape)[:60]} does not fit the schema")
    if ndim and shape[0] > MAX_SEQUENCES:
        raise _fail(src, name, f"N={shape[0]} exceeds the maximum of {MAX_SEQUENCES} sequences")
    if ndim == 3 and shape[1] > MAX_FRAMES:
        raise _fail(src, name, f"T={shape[1]} exceeds the maximum of {MAX_FRAMES} frames")
    if dtype.kind == "U" and dtype.itemsize > 4 * _MAX_STR_CHARS:
        raise _fail(src, name, f"strings of {dtype.itemsize // 4} characters exceed {_MAX_STR_CHARS}")
    return math.prod(shape) * dtype.itemsize  # exact: a Python int does not wrap around


def _read_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, src: str, name: str, budget: int,
                 ) -> tuple[np.ndarray, int]:
    """Read one ``.npy`` member whose header has been checked, whose stored size matches it and whose data fits
    in the ``budget`` bytes left; nothing is decompressed beyond the header before these checks."""
    with zf.open(info) as f:
        version = np.lib.format.read_magic(f)
        if version not in ((1, 0), (2, 0)):
            raise _fail(src, name, f"unsupported .npy version {version}")
        reader = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
        shape, fortran, dtype = reader(f)
        nbytes = _check_header(src, name, dtype, shape)
        if info.file_size != f.tell() + nbytes:
            raise _fail(src, name, f"stored size {info.file_size} disagrees with its header {shape} {dtype}")
        if budget < nbytes:
            raise _fail(src, name, f"arrays exceed {MAX_ARRAY_BYTES} bytes in all")
        data = f.read(nbytes)
    array = np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C")
    return array.copy(), nbytes


def read_motions(path: str | os.PathLike[str]) -> Motions:
    """Load and validate a motion file with bounds: headers are checked before decompressing, no pickles."""
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise FileNotFoundError(f"{src}: motion file not found")
    data: dict[str, np.ndarray] = {}
    try:
        with zipfile.ZipFile(path) as zf:
            members = zf.infolist()
            names = [m.filename for m in members]
            for member, info in zip(names, members, strict=True):
                field_name = member.removesuffix(".npy")
                if field_name not in _SCHEMA or not member.endswith(".npy") or names.count(member) > 1:
                    raise MotionFileError(f"{src}: member {member!a}: unknown or repeated field")
                if info.flag_bits & 0x1:  # zipfile would ask for a password (a RuntimeError)
                    raise MotionFileError(f"{src}: member {member!a}: encrypted")
            declared = sum(info.file_size for info in members)  # from the zip directory, before any data
            if declared > MAX_ARRAY_BYTES + _HEADER_BYTES * len(members):
                raise MotionFileError(f"{src}: members declare {declared} bytes, more than the {MAX_ARRAY_BYTES} "
                                      "allowed")
            budget = MAX_ARRAY_BYTES
            for info in members:
                name = info.filename.removesuffix(".npy")
                data[name], nbytes = _read_member(zf, info, src, name, budget)
                budget -= nbytes
    except MotionFileError:
        raise
    except MemoryError:
        raise MemoryError(f"{src}: out of memory reading the motion file") from None
    except (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, ValueError, OSError, OverflowError,
            SyntaxError, tokenize.TokenError) as exc:  # the last three: numpy's parser of a damaged .npy header
        detail = " ".join(str(exc).split())[:120]
        raise MotionFileError(f"{src}: not a valid motion file ({type(exc).__name__}: {detail})") from None
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        raise _fail(src, missing[0], "missing")
    return Motions(
        angles_deg=data["angles_deg"],
        lengths=data["lengths"],
        labels=data["labels"],
        fps=float(data["fps"]),
        arm_up=data.get("arm_up"),
        hand_open=data.get("hand_open"),
        split=data.get("split"),
        source=src,
        representation=str(data["representation"]) if "representation" in data else "dataset",
    )


def write_motions(path: str | os.PathLike[str], motions: Motions) -> Path:
    """Validate and write a motion file atomically; returns the path written."""
    path = Path(path)
    validate(motions)
    arrays: dict[str, np.ndarray] = {
        "angles_deg": motions.angles_deg,
        "lengths": motions.lengths.astype(np.int64),
        "labels": motions.labels,
        "fps": np.float64(motions.fps),
    }
    for name in _OPTIONAL:
        value = getattr(motions, name)
        if value is not None:
            arrays[name] = value
    total = sum(_check_header(str(path), name, np.asarray(a).dtype, np.shape(a)) for name, a in arrays.items())
    if total > MAX_ARRAY_BYTES:  # what read_motions would refuse
        raise MotionFileError(f"{path}: arrays of {total} bytes exceed the {MAX_ARRAY_BYTES} a motion file may hold")
    if motions.representation != "dataset":
        arrays["representation"] = np.asarray(motions.representation)
    atomic_write(path, lambda f: np.savez_compressed(f, **arrays))
    return path
