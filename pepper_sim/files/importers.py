"""Import demonstrations into `Motions`: the ICDL 2022 pickle layout and OpenPose ``--write_json`` folders.

Every file is validated before anything is returned; an error names the file, the field and the
value. Pickles go through `pepper_sim.files.safe_pickle` (never plain ``pickle.load``).
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np

from pepper_sim.errors import PepperSimError
from pepper_sim.files.bounded_read import read_bounded_text
from pepper_sim.files.labels import LABEL_RULE, check_label
from pepper_sim.files.motion_file import FPS, MAX_FRAMES, SPLITS, Motions, read_motions
from pepper_sim.files.pose_angles import COLUMNS, DEFAULT_REPRESENTATION, LAYOUTS, KeypointError, keypoints_to_columns
from pepper_sim.files.safe_pickle import load_array_pickle

SPLIT_FOLDERS = {"train": "traindata", "test": "testdata"}
ICDL_CLASSES = ("dance", "fly", "wave")  # the classes of the ICDL 2022 dataset
POSES_FILE = "poses.pkl"
FOLDER_PATTERN = re.compile(rf"(?P<label>{LABEL_RULE})_(?P<index>[0-9]+)", re.ASCII)  # used with fullmatch
FLAG_VALUES = (0.0, 100.0)
MAX_ABS_ANGLE = 180.0


def parse_folder_name(path: Path) -> tuple[str, int]:
    """``wave_12`` -> ("wave", 12); anything else raises PepperSimError."""
    match = FOLDER_PATTERN.fullmatch(path.name)
    if match is None:
        raise PepperSimError(f"{path}: field 'folder name': {path.name!r} is not '<label>_<index>' (no label)")
    return match["label"], int(match["index"])


def validate_columns(array: np.ndarray, source: str) -> np.ndarray:
    """Check a (T, 8) dataset array (numeric, finite, 1 <= T <= MAX_FRAMES, angles within ±180, flags 0/100)."""
    if not isinstance(array, np.ndarray) or array.dtype.kind not in "fiu":
        raise PepperSimError(f"{source}: field 'poses': non-numeric content (dtype {getattr(array, 'dtype', '?')})")
    if array.ndim != 2 or array.shape[1] != len(COLUMNS):
        raise PepperSimError(f"{source}: field 'poses': shape must be (T, {len(COLUMNS)}), got {array.shape}")
    t = array.shape[0]
    if t == 0:
        raise PepperSimError(f"{source}: field 'poses': empty sequence (T=0)")
    if t > MAX_FRAMES:
        raise PepperSimError(f"{source}: field 'poses': T={t} exceeds the maximum of {MAX_FRAMES} frames")
    a = array.astype(np.float64)
    bad = np.argwhere(~np.isfinite(a))
    if bad.size:
        j, c = bad[0]
        raise PepperSimError(f"{source}: field '{COLUMNS[c]}': non-finite value {a[j, c]} at frame {j}")
    bad = np.argwhere(np.abs(a[:, :4]) > MAX_ABS_ANGLE)
    if bad.size:
        j, c = bad[0]
        raise PepperSimError(
            f"{source}: field '{COLUMNS[c]}': value {a[j, c]} at frame {j} outside ±{MAX_ABS_ANGLE}")
    bad = np.argwhere(~np.isin(a[:, 4:], FLAG_VALUES))
    if bad.size:
        j, c = bad[0]
        raise PepperSimError(f"{source}: field '{COLUMNS[c + 4]}': value {a[j, c + 4]} at frame {j} is not 0 or 100")
    return a


def motions_from_columns(columns: list[np.ndarray], labels: list[str], *, fps: float = FPS,
                         split: list[str] | None = None, source: str = "<memory>",
                         with_hands: bool = True, representation: str = DEFAULT_REPRESENTATION) -> Motions:
    """Turn validated (T_i, 8) arrays of ``representation`` into Motions (angles, arm_up, hand_open)."""
    return Motions.from_sequences(
        [c[:, :4].astype(np.float32) for c in columns],
        labels,
        fps=fps,
        arm_up=[c[:, 4:6] >= 50 for c in columns],
        hand_open=[c[:, 6:8] >= 50 for c in columns] if with_hands else None,
        split=split,
        source=source,
        representation=representation,
    )


def load_icdl2022(root: str | os.PathLike[str]) -> Motions:
    """Read ``traindata|testdata/<label>_<i>/poses.pkl`` under ``root``; ``split`` is filled from the folder.

    Order: train before test, then label (alphabetical), then the folder's index.
    """
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: ICDL 2022 folder not found")
    found = [(s, root / f) for s, f in SPLIT_FOLDERS.items() if (root / f).is_dir()]
    if not found:
        raise PepperSimError(f"{root}: field 'layout': neither {' nor '.join(SPLIT_FOLDERS.values())} exists")
    entries: list[tuple[int, str, int, Path]] = []
    for split, folder in found:
        for demo in sorted(p for p in folder.iterdir() if p.is_dir() and not p.name.startswith(".")):
            label, index = parse_folder_name(demo)
            entries.append((SPLITS.index(split), label, index, demo))
    if not entries:
        raise PepperSimError(f"{root}: field 'demonstrations': no '<label>_<index>' folders found")
    entries.sort(key=lambda e: e[:3])
    columns = [validate_columns(load_array_pickle(demo / POSES_FILE), str(demo / POSES_FILE))
               for _, _, _, demo in entries]
    return motions_from_columns(columns, [e[1] for e in entries], fps=FPS,
                                split=[SPLITS[e[0]] for e in entries], source=str(root))


def load_motions(src: str | os.PathLike[str]) -> Motions:
    """A folder is read as the ICDL 2022 layout, anything else as a motion file."""
    path = Path(src)
    return load_icdl2022(path) if path.is_dir() else read_motions(path)


def _frame_keypoints(path: Path) -> tuple[np.ndarray, np.ndarray | None]:
    """One OpenPose JSON -> ((K, 3) body keypoints of people[0], (2, 21, 3) hands or None)."""
    try:
        doc = json.loads(read_bounded_text(path, what="OpenPose frame"))
    except (json.JSONDecodeError, RecursionError) as exc:
        raise PepperSimError(f"{path}: not valid JSON ({exc})") from None
    people = doc.get("people") if isinstance(doc, dict) else None
    if not isinstance(people, list):
        raise PepperSimError(f"{path}: field 'people': missing or not a list")
    if not people:
        raise PepperSimError(f"{path}: field 'people': no person detected (empty list)")
    person = people[0]
    if not isinstance(person, dict) or "pose_keypoints_2d" not in person:
        raise PepperSimError(f"{path}: field 'people[0].pose_keypoints_2d': missing")
    body = _numbers(person["pose_keypoints_2d"], path, "people[0].pose_keypoints_2d")
    if body.size not in {3 * k for k in LAYOUTS.values()}:
        raise PepperSimError(f"{path}: field 'people[0].pose_keypoints_2d': {body.size} numbers, expected "
                             f"{' or '.join(str(3 * k) for k in LAYOUTS.values())} (COCO-18 or BODY_25)")
    keys = ("hand_right_keypoints_2d", "hand_left_keypoints_2d")
    if not all(isinstance(person.get(k), list) and len(person[k]) == 63 for k in keys):
        return body.reshape(-1, 3), None
    hands = np.stack([_numbers(person[k], path, f"people[0].{k}").reshape(21, 3) for k in keys])
    return body.reshape(-1, 3), hands


def _numbers(values: object, path: Path, field: str) -> np.ndarray:
    if not isinstance(values, list) or not all(isinstance(v, int | float) and not isinstance(v, bool)
                                               for v in values):
        raise PepperSimError(f"{path}: field '{field}': not a list of numbers")
    try:
        array = np.asarray(values, dtype=np.float64)
    except OverflowError:
        raise PepperSimError(f"{path}: field '{field}': number too large") from None
    if not np.isfinite(array).all():
        raise PepperSimError(f"{path}: field '{field}': non-finite value")
    return array


def _frame_order(path: Path) -> list[str | int]:
    """Natural sort key: ``frame_10.json`` after ``frame_2.json`` (OpenPose's own names are zero-padded)."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path.name)]


def _openpose_sequence(folder: Path, representation: str) -> tuple[np.ndarray, bool]:
    """One folder of per-frame JSONs -> ((T, 8) validated columns, whether every frame had hand keypoints)."""
    files = sorted(folder.glob("*.json"), key=_frame_order)
    if not files:
        raise PepperSimError(f"{folder}: field 'frames': no OpenPose *.json files")
    if len(files) > MAX_FRAMES:
        raise PepperSimError(f"{folder}: field 'frames': T={len(files)} exceeds the maximum of {MAX_FRAMES} frames")
    frames = [_frame_keypoints(f) for f in files]
    sizes = {kp.shape[0] for kp, _ in frames}
    if len(sizes) != 1:
        raise PepperSimError(f"{folder}: field 'pose_keypoints_2d': frames mix layouts ({sorted(sizes)} keypoints)")
    layout = {k: name for name, k in LAYOUTS.items()}[sizes.pop()]
    hands = None if any(h is None for _, h in frames) else np.stack([h for _, h in frames])
    try:
        columns = keypoints_to_columns(np.stack([kp for kp, _ in frames]), layout, hands=hands,
                                       representation=representation)
    except KeypointError as exc:
        raise PepperSimError(f"{folder}: {exc}") from None
    return validate_columns(columns, str(folder)), hands is not None


def load_openpose(folder: str | os.PathLike[str], label: str | None = None, *, fps: float = FPS,
                  representation: str = DEFAULT_REPRESENTATION) -> Motions:
    """Read an OpenPose ``--write_json`` folder (one JSON per frame) as one sequence, or a folder of such folders.

    Without ``label`` each sequence folder's name must be ``<label>_<index>``. Missing keypoints
    are interpolated (see `pepper_sim.files.pose_angles`). Hand columns are filled only when every frame
    carries hand keypoints; otherwise ``hand_open`` is absent. ``representation``: the dataset's columns or the
    frontal ones (arms over the head, the forearm's side; `pepper_sim.files.pose_angles`).
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: OpenPose folder not found")
    if label is not None:
        check_label(label, str(folder))
    has_json = any(folder.glob("*.json"))
    seq_dirs = [folder] if has_json else sorted(
        p for p in folder.iterdir() if p.is_dir() and not p.name.startswith("."))
    if not seq_dirs:
        raise PepperSimError(f"{folder}: field 'frames': no OpenPose *.json files or sequence folders")
    labels = [label if label is not None else parse_folder_name(d)[0] for d in seq_dirs]
    sequences = [_openpose_sequence(d, representation) for d in seq_dirs]
    return motions_from_columns([c for c, _ in sequences], labels, fps=fps, source=str(folder),
                                with_hands=all(h for _, h in sequences), representation=representation)
