"""Figures: the drawn data is the data given, files are real images written atomically."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from evaluation.errors import EvaluationError
from evaluation.features import sequence_features
from evaluation.plots import (
    accuracy_matrix_figure,
    feature_histograms_figure,
    learning_curves_figure,
    plot_accuracy_matrix,
    plot_feature_histograms,
    plot_learning_curves,
)
from pepper_sim.files.importers import load_icdl2022


def _rows() -> list[dict]:
    rows = []
    for step in range(1, 7):
        taught = "wave" if step <= 3 else "fly"
        demos = step if step <= 3 else step - 3
        rob = {"wave": {"difficult": 0.1 * step, "medium": 0.12 * step, "easy": 0.15 * step}}
        if taught == "fly":
            rob["fly"] = {"difficult": 0.05 * demos, "medium": 0.2 * demos, "easy": 0.3 * demos}
        rows.append({"class": taught, "demos_seen": demos, "step": step, "robustness": rob,
                     "diversity": dict.fromkeys(rob, 0.8), "test_loss": {c: 1.0 / step for c in rob},
                     "class_success": dict.fromkeys(rob, 0.5), "train_rc": 0.1, "train_kl": 0.2})
    return rows


def test_learning_curves_draw_each_class_and_level() -> None:
    rows = _rows()
    fig = learning_curves_figure(rows, title="naive")
    axes = fig.axes
    assert len(axes) == 6  # 2 classes x (robustness, diversity, test loss)
    top_wave, top_fly, div_wave, div_fly, loss_wave = axes[:5]
    assert [ln.get_label() for ln in top_wave.get_lines()] == ["difficult", "medium", "easy"]
    np.testing.assert_allclose(top_wave.get_lines()[1].get_ydata(), [0.12 * s for s in range(1, 7)])
    fly_medium = np.asarray(top_fly.get_lines()[1].get_ydata(), dtype=float)
    assert np.isnan(fly_medium[:3]).all() and np.allclose(fly_medium[3:], [0.2, 0.4, 0.6])
    np.testing.assert_allclose(div_fly.get_lines()[0].get_ydata()[3:], 0.8)
    np.testing.assert_allclose(loss_wave.get_lines()[0].get_ydata(), [1.0 / s for s in range(1, 7)])
    assert top_wave.get_title() == "wave" and top_fly.get_title() == "fly"
    assert top_wave.get_ylim() == (0.0, 1.05) and div_wave.get_ylim() == div_fly.get_ylim()  # its own axis
    assert fig.get_suptitle() == "naive"
    # one legend for the figure, outside every axes, so that it hides no curve
    assert all(ax.get_legend() is None for ax in axes) and len(fig.legends) == 1
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend == ["difficult", "medium", "easy", "diversity (1 = as varied as the demonstrations)", "test loss",
                      "this class taught", "another class taught"]
    assert learning_curves_figure(rows).get_suptitle().startswith("Learning curves")


def test_the_legend_and_the_diversity_axis_leave_every_curve_visible() -> None:
    rows = _rows()
    for row in rows:
        row["diversity"] = dict.fromkeys(row["robustness"], 1.32)  # above the robustness axis' 1.05
    fig = learning_curves_figure(rows)
    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    legend = fig.legends[0].get_window_extent(renderer)
    assert not any(legend.overlaps(ax.get_window_extent(renderer)) for ax in fig.axes)
    robustness, diversity = fig.axes[:2], fig.axes[2:4]  # rows: robustness, diversity, test loss
    assert all(ax.get_ylim()[1] >= 1.32 for ax in diversity) and all(ax.get_ylim()[1] == 1.05 for ax in robustness)
    # the shading of the steps another class was taught is visibly darker than white
    shades = {tuple(p.get_facecolor()[:3]) for ax in fig.axes for p in ax.patches}
    assert min(sum(c) / 3 for c in shades) < 0.9


def test_learning_curve_file_is_a_png(tmp_path: Path) -> None:
    path = plot_learning_curves(_rows(), tmp_path / "plots" / "curves.png")
    img = iio.imread(path)
    assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 600 and img.std() > 10
    assert [p.name for p in (tmp_path / "plots").iterdir()] == ["curves.png"]  # no temporary file left


def test_bad_rows_and_suffix_write_nothing(tmp_path: Path) -> None:
    bad = _rows()
    del bad[2]["robustness"]
    with pytest.raises(EvaluationError, match="row 2"):
        plot_learning_curves(bad, tmp_path / "c.png")
    with pytest.raises(EvaluationError, match="suffix"):
        plot_learning_curves(_rows(), tmp_path / "c.bmp")
    assert not list(tmp_path.iterdir())


def test_accuracy_matrix_heatmap_annotates_values(tmp_path: Path) -> None:
    m = np.array([[0.9, 0.2], [np.nan, 0.75]])
    fig = accuracy_matrix_figure(m, ["wave", "fly"])
    texts = sorted(t.get_text() for t in fig.axes[0].texts)
    assert texts == ["-", "0.20", "0.75", "0.90"]
    assert fig.axes[1].get_ylabel() == "medium robustness"  # the colour bar
    assert iio.imread(plot_accuracy_matrix(m, ["wave", "fly"], tmp_path / "m.png")).shape[2] in (3, 4)
    with pytest.raises(EvaluationError, match="shape"):
        accuracy_matrix_figure(m, ["wave"])


def test_feature_histograms_count_every_training_demo(icdl_dir: Path, tmp_path: Path) -> None:
    train = load_icdl2022(icdl_dir).where(split="train")
    fig = feature_histograms_figure(train)
    assert len(fig.axes) == 8
    feats = sequence_features(train.angles_deg, train.lengths)
    for k, ax in enumerate(fig.axes):
        f, j = divmod(k, 4)
        counts = sum(p.get_height() for p in ax.patches)
        assert counts == len(train)  # 20 demos x 3 classes, all inside the bins
        lo, hi = ax.patches[0].get_x(), max(p.get_x() + p.get_width() for p in ax.patches)
        assert lo <= feats[:, j, f].min() + 1e-9 and hi >= feats[:, j, f].max() - 1e-9
    assert plot_feature_histograms(train, tmp_path / "fig3.svg").read_text().lstrip().startswith("<?xml")
