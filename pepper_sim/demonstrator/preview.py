"""Contact sheets of class specs: a person sees a gesture before teaching it (`pepper-imitate demo --preview`).

Each class is one row: a caption (label and description) over ``frames`` images of its template
(`generator.template`: every range at its middle, no noise) rendered on the demonstrator's stage at
evenly spaced times, each stamped with its normalised time.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from pepper_sim.demonstrator.generator import template
from pepper_sim.demonstrator.skeleton import pose_to_qpos
from pepper_sim.demonstrator.spec import ClassSpec, SpecError
from pepper_sim.demonstrator.stage import Stage
from pepper_sim.files.atomic_io import atomic_write

CAPTION_PX = 22  # height of a row's caption strip at scale 1
WHITE, DARK = (255, 255, 255), (30, 30, 30)
SHEET_SUFFIXES = (".png",)


def template_frames(spec: ClassSpec, stage: Stage, frames: int) -> tuple[np.ndarray, np.ndarray]:
    """(frames, H, W, 3) images of the template at evenly spaced frames and their normalised times."""
    perf = template(spec)
    n = len(perf.hinge_deg)
    index = np.unique(np.rint(np.linspace(0, n - 1, frames)).astype(int))
    images = stage.render(pose_to_qpos(perf.hinge_deg[index], perf.hand_open[index]))
    return images, index / (n - 1)


def _text(img: np.ndarray, text: str, org: tuple[int, int], size: float, colour: tuple[int, int, int]) -> None:
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, size, colour, 1, cv2.LINE_AA)


def sheet_row(spec: ClassSpec, stage: Stage, frames: int = 6, scale: float = 1.0) -> np.ndarray:
    """One row of the contact sheet: caption strip over the template's frames side by side (RGB uint8)."""
    images, times = template_frames(spec, stage, frames)
    tiles = []
    for img, t in zip(images, times, strict=True):
        tile = cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA) if scale != 1.0 else img.copy()
        _text(tile, f"t {t:.2f}", (4, tile.shape[0] - 6), 0.4, WHITE)
        tiles.append(tile)
    strip = np.concatenate(tiles, axis=1)
    caption = np.full((CAPTION_PX, strip.shape[1], 3), DARK, dtype=np.uint8)
    _text(caption, f"{spec.label}: {spec.description}" if spec.description else spec.label, (6, 15), 0.45, WHITE)
    return np.concatenate([caption, strip], axis=0)


def contact_sheet(specs: list[ClassSpec], frames: int = 6, scale: float = 1.0, stage: Stage | None = None,
                  ) -> np.ndarray:
    """Rows of `sheet_row`, one per spec, stacked (RGB uint8)."""
    if not 2 <= frames <= 24:
        raise SpecError(f"field 'frames': {frames!r} is not in 2..24")
    if not 0.1 <= scale <= 4.0:
        raise SpecError(f"field 'scale': {scale!r} is not in 0.1..4")
    own = stage is None
    stage = Stage() if stage is None else stage
    try:
        rows = [sheet_row(spec, stage, frames, scale) for spec in specs]
    finally:
        if own:
            stage.close()
    width = max(r.shape[1] for r in rows)
    rows = [np.pad(r, ((0, 0), (0, width - r.shape[1]), (0, 0))) for r in rows]
    return np.concatenate(rows, axis=0)


def write_sheet(path: str | os.PathLike[str], sheet: np.ndarray) -> Path:
    """Write an RGB image as PNG, atomically."""
    path = Path(path)
    if path.suffix.lower() not in SHEET_SUFFIXES:
        raise SpecError(f"{path}: field 'out': the contact sheet's suffix must be one of {SHEET_SUFFIXES}")
    ok, data = cv2.imencode(".png", cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))
    if not ok:
        raise SpecError(f"{path}: the contact sheet could not be encoded")
    return atomic_write(path, lambda f: f.write(data.tobytes()))
