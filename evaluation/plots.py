"""Figures: learning curves (the paper's Fig. 5/6), the accuracy matrix, feature histograms (Fig. 3).

Figures are drawn on a private Agg canvas (no pyplot state, no display) and written atomically;
the format follows the path's suffix (png, pdf, svg).
"""

from __future__ import annotations

import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from evaluation.errors import EvaluationError
from evaluation.features import FEATURES, sequence_features
from evaluation.forgetting import validate_rows
from evaluation.intervals import DEFAULT_LEVEL, LEVELS
from pepper_sim.files.atomic_io import atomic_write
from pepper_sim.files.motion_file import PLANAR_COLUMNS, Motions

FORMATS = ("png", "pdf", "svg")
LEVEL_COLORS = {"easy": "tab:green", "medium": "tab:orange", "difficult": "tab:red"}
# Background of the steps when the column's own class was taught, and when another one was.
SHADE_OWN, SHADE_OTHER = "#c9dff2", "#e3e3e3"


def _save(fig: Figure, path: str | os.PathLike[str]) -> Path:
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower()
    if fmt not in FORMATS:
        raise EvaluationError(f"{path}: field 'path': suffix {path.suffix!r} is not one of "
                              f"{['.' + f for f in FORMATS]}")
    FigureCanvasAgg(fig)
    buffer = io.BytesIO()
    fig.savefig(buffer, format=fmt, dpi=100)
    return atomic_write(path, lambda f: f.write(buffer.getvalue()))


def _curve_classes(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    taught = [row["class"] for row in rows]
    measured = [label for row in rows for label in row["robustness"]]
    return list(dict.fromkeys(taught + measured))


def plot_learning_curves(curve_rows: Sequence[Mapping[str, Any]], path: str | os.PathLike[str],
                         title: str | None = None) -> Path:
    """Write `learning_curves_figure` (the paper's Fig. 5/6 layout) to ``path``."""
    return _save(learning_curves_figure(curve_rows, title), path)


def learning_curves_figure(curve_rows: Sequence[Mapping[str, Any]], title: str | None = None) -> Figure:
    """One column per class, over the global step: robustness at the 3 levels on top, the samples' diversity on
    its own axis below it (when measured), that class's test loss at the bottom; shaded spans mark when each
    class was taught; one legend under the panels, outside the data."""
    validate_rows(curve_rows)
    classes = _curve_classes(curve_rows)
    steps = np.array([row["step"] for row in curve_rows])
    diversity = {label: [row.get("diversity", {}).get(label, np.nan) for row in curve_rows] for label in classes}
    with_diversity = not all(np.isnan(values).all() for values in diversity.values())
    panels = ["robustness", *(["diversity"] if with_diversity else []), "test loss"]
    fig = Figure(figsize=(4.0 * len(classes), 2.6 * len(panels) + 1.0), layout="constrained")
    axes = fig.subplots(len(panels), len(classes), squeeze=False, sharex=True)
    spans = _taught_spans(curve_rows)
    top_div = max(1.05, 1.05 * np.nanmax([1.0, *(v for values in diversity.values() for v in values)]))
    for c, label in enumerate(classes):
        column = dict(zip(panels, axes[:, c], strict=True))
        for lv in LEVELS:
            values = [row["robustness"].get(label, {}).get(lv, np.nan) for row in curve_rows]
            column["robustness"].plot(steps, values, color=LEVEL_COLORS[lv], label=lv, marker=".", markersize=3)
        column["robustness"].set_ylim(0.0, 1.05)
        if with_diversity:
            column["diversity"].plot(steps, diversity[label], color="black", marker=".", markersize=3,
                                     label="diversity (1 = as varied as the demonstrations)")
            column["diversity"].set_ylim(0.0, top_div)  # one scale for every class
        loss = [row.get("test_loss", {}).get(label, np.nan) for row in curve_rows]
        column["test loss"].plot(steps, loss, color="tab:blue", label="test loss")
        for taught, (lo, hi) in spans:
            for ax in column.values():
                ax.axvspan(lo - 0.5, hi + 0.5, color=SHADE_OWN if taught == label else SHADE_OTHER, zorder=0,
                           linewidth=0)
        column["robustness"].set_title(label)
        column["test loss"].set_xlabel("demonstrations presented")
    for r, name in enumerate(panels):
        axes[r, 0].set_ylabel(name)
    handles, labels = [], []
    for ax in axes[:, 0]:
        h, lab = ax.get_legend_handles_labels()
        handles += h
        labels += lab
    handles += [Patch(color=SHADE_OWN), Patch(color=SHADE_OTHER)]
    labels += ["this class taught", "another class taught"]
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 4), fontsize="small")
    fig.suptitle(title or "Learning curves: robustness of each class and its test loss, per demonstration presented")
    return fig


def _taught_spans(rows: Sequence[Mapping[str, Any]]) -> list[tuple[str, tuple[int, int]]]:
    """Contiguous runs of rows taught on one class -> (class, (first step, last step))."""
    spans: list[tuple[str, tuple[int, int]]] = []
    for row in rows:
        if spans and spans[-1][0] == row["class"]:
            spans[-1] = (row["class"], (spans[-1][1][0], row["step"]))
        else:
            spans.append((row["class"], (row["step"], row["step"])))
    return spans


def plot_accuracy_matrix(matrix: np.ndarray, classes: Sequence[str], path: str | os.PathLike[str],
                         level: str = DEFAULT_LEVEL) -> Path:
    """Write `accuracy_matrix_figure` to ``path``."""
    return _save(accuracy_matrix_figure(matrix, classes, level), path)


def accuracy_matrix_figure(matrix: np.ndarray, classes: Sequence[str], level: str = DEFAULT_LEVEL) -> Figure:
    """Heatmap of R[i, j] (robustness of class i after finishing class j), annotated; NaN cells show '-'."""
    m = np.asarray(matrix, dtype=float)
    if m.shape != (len(classes), len(classes)):
        raise EvaluationError(f"field 'matrix': shape {m.shape} does not match {len(classes)} classes")
    fig = Figure(figsize=(1.2 * len(classes) + 2.5, 1.0 * len(classes) + 1.5), layout="constrained")
    ax = fig.subplots()
    image = ax.imshow(np.ma.masked_invalid(m), vmin=0.0, vmax=1.0, cmap="viridis")
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            text = "-" if np.isnan(m[i, j]) else f"{m[i, j]:.2f}"
            ax.text(j, i, text, ha="center", va="center", color="white" if m[i, j] < 0.6 else "black")
    ax.set_xticks(range(len(classes)), classes)
    ax.set_yticks(range(len(classes)), classes)
    ax.set_xlabel("after finishing class")
    ax.set_ylabel("robustness of class")
    ax.set_title(f"accuracy matrix ({level})")
    fig.colorbar(image, ax=ax, label=f"{level} robustness")
    return fig


def plot_feature_histograms(motions: Motions, path: str | os.PathLike[str], bins: int = 10) -> Path:
    """Write `feature_histograms_figure` (the paper's Fig. 3) to ``path``."""
    return _save(feature_histograms_figure(motions, bins), path)


def feature_histograms_figure(motions: Motions, bins: int = 10) -> Figure:
    """Per joint, histograms of the sequences' means (top) and SDs (bottom), one colour per class."""
    feats = sequence_features(motions.angles_deg, motions.lengths)
    fig = Figure(figsize=(16.0, 6.5), layout="constrained")
    axes = fig.subplots(2, 4, squeeze=False)
    for f, feat in enumerate(FEATURES):
        for j, joint in enumerate(PLANAR_COLUMNS):
            ax = axes[f, j]
            values = feats[:, j, f]
            edges = np.histogram_bin_edges(values, bins=bins * len(motions.classes))
            for label in motions.classes:
                ax.hist(values[motions.labels == label], bins=edges, alpha=0.6, label=label)
            ax.set_title(f"{joint} {feat.upper() if feat == 'sd' else feat}", fontsize="medium")
            ax.set_xlabel("degrees")
    axes[0, 0].set_ylabel("sequences")
    axes[1, 0].set_ylabel("sequences")
    axes[0, -1].legend(fontsize="small")
    fig.suptitle("Per-sequence joint features by class (mean and SD of each planar angle)")
    return fig


def plot_average_accuracy(curves: Mapping[str, Sequence[float]], path: str | os.PathLike[str],
                          spread: Mapping[str, Sequence[float]] | None = None) -> Path:
    """Average accuracy (`evaluation.continual.average_accuracy`) against experiences, one line per name (a
    strategy), with a +- band from ``spread`` (e.g. the SD over runs) where given."""
    if not curves or any(len(c) == 0 for c in curves.values()):
        raise EvaluationError("field 'curves': expected one non-empty curve per name")
    fig = Figure(figsize=(6.5, 4.0), layout="constrained")
    ax = fig.subplots()
    for name, curve in curves.items():
        x = np.arange(1, len(curve) + 1)
        ax.plot(x, curve, marker="o", label=name)
        if spread is not None and name in spread:
            mean, sd = np.asarray(curve, float), np.asarray(spread[name], float)
            ax.fill_between(x, mean - sd, mean + sd, alpha=0.15)
    ax.set_xlabel("experience (classes taught)")
    ax.set_ylabel("average medium robustness")
    ax.set_ylim(0.0, 1.02)
    ax.set_xticks(range(1, max(len(c) for c in curves.values()) + 1))
    ax.legend()
    return _save(fig, path)
