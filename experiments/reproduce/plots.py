"""Fig. 4, 5 and 6 of the paper from the aggregated reproduction: mean curves with a +- SD band over seeds.

Legends sit outside the axes (under the panels), so that they never hide a curve.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from evaluation.intervals import LEVELS
from evaluation.plots import LEVEL_COLORS
from pepper_sim.files.atomic_io import atomic_write

# The report page's caption of each figure file.
CAPTIONS = {
    "fig4": "Fig. 4: robustness of the dance VAE against demonstrations, per optimiser (left) and latent size (right)",
    "fig5": "Fig. 5: each class's own VAE, robustness at the three tolerances (top) and test loss (bottom)",
    "fig6": "Fig. 6: one VAE taught the classes in sequence, per strategy: each class's robustness and test loss",
    "tradeoff": "robustness against diversity as the sampling temperature T grows, and the real test demos",
}


def plot_fig4(path: Path, optimizers: dict[str, Any] | None, latents: dict[str, Any] | None, level: str) -> Path:
    """Robustness of the dance VAE against demonstrations: per optimiser (left), per latent size (right)."""
    plt = _pyplot()
    panels = [(title, exp) for title, exp in (("optimiser", optimizers), ("latent size", latents)) if exp]
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 3.8), squeeze=False)
    for ax, (title, exp) in zip(axes[0], panels, strict=True):
        for value, agg in exp["values"].items():
            curve = agg["classes"]["dance"]["curve"]
            _band(ax, curve["x"], curve["robustness"][level], label=f"{value}")
        _style(ax, f"dance: {title} ({level})", "demonstrations", "robustness", ylim=(0, 1.02))
        _legend_below(ax, title)
    return _save(fig, path)


def plot_fig5(path: Path, fig5: dict[str, Any]) -> Path:
    """Per class-specific VAE: robustness at the three levels (top) and test loss (bottom) against demos."""
    plt = _pyplot()
    labels = list(fig5["values"])
    fig, axes = plt.subplots(2, len(labels), figsize=(4.2 * len(labels), 6.5), squeeze=False)
    for j, label in enumerate(labels):
        curve = fig5["values"][label]["classes"][label]["curve"]
        for lv in LEVELS:
            _band(axes[0, j], curve["x"], curve["robustness"][lv], label=lv, color=LEVEL_COLORS[lv])
        _style(axes[0, j], label, "demonstrations", "robustness", ylim=(0, 1.02))
        _band(axes[1, j], curve["x"], curve["test_loss"], label="test loss", color="tab:blue")
        _style(axes[1, j], "", "demonstrations", "test loss")
    return _save(fig, path, legend=_figure_legend(fig, axes))


def plot_fig6(path: Path, fig6: dict[str, Any], level: str) -> Path:
    """Per strategy: each class's robustness (top) and test loss (bottom) against demonstrations presented."""
    plt = _pyplot()
    strategies = list(fig6["values"])
    fig, axes = plt.subplots(2, len(strategies), figsize=(4.6 * len(strategies), 6.5), squeeze=False)
    for j, strategy in enumerate(strategies):
        for label, cls in fig6["values"][strategy]["classes"].items():
            _band(axes[0, j], cls["curve"]["x"], cls["curve"]["robustness"][level], label=label)
            _band(axes[1, j], cls["curve"]["x"], cls["curve"]["test_loss"], label=label)
        _style(axes[0, j], f"{strategy} ({level})", "demonstrations presented", "robustness", ylim=(0, 1.02))
        _style(axes[1, j], "", "demonstrations presented", "test loss")
    return _save(fig, path, legend=_figure_legend(fig, axes))


def plot_tradeoff(path: Path, tradeoff: dict[str, Any]) -> Path:
    """Robustness against diversity over the sampling temperatures, per strategy, and the real test demos' point.

    Each strategy's temperature labels sit on their own side of its curve (the first below, the next above),
    every other one farther out, so that neighbouring points and the two curves' labels do not overlap; the
    axes leave room above 1.0 for them and the legend sits under the axes.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 5.6))
    for i, (name, curve) in enumerate(tradeoff["strategies"].items()):
        line, = ax.plot(curve["diversity"], curve["robustness"], marker="o", label=name)
        side = -1 if i % 2 == 0 else 1
        for k, (t, x, y) in enumerate(zip(tradeoff["temperatures"], curve["diversity"], curve["robustness"],
                                          strict=True)):
            ax.annotate(f"T={t:g}", (x, y), textcoords="offset points", xytext=(0, side * (9 + 11 * (k % 2))),
                        ha="center", va="center", fontsize=7, color=line.get_color(),
                        arrowprops={"arrowstyle": "-", "color": line.get_color(), "lw": 0.5, "shrinkA": 0,
                                    "shrinkB": 3})
    real = tradeoff["real"]
    ax.plot([real["diversity"]], [real["robustness"]], marker="*", markersize=14, linestyle="none", color="black",
            label="real test demos")
    ax.set_xlim(left=-0.02)
    _style(ax, "robustness vs diversity over sampling temperatures T", "diversity (1 = as varied as the real demos)",
           f"robustness ({tradeoff['level']})", ylim=(-0.08, 1.15))
    _legend_below(ax)
    return _save(fig, path)


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _band(ax: Any, x: list[int], series: dict[str, list[float | None]], label: str, color: str | None = None) -> None:
    mean = np.array([np.nan if v is None else v for v in series["mean"]], dtype=float)
    std = np.array([np.nan if v is None else v for v in series["std"]], dtype=float)
    (line,) = ax.plot(x, mean, marker=".", label=label, color=color)
    ax.fill_between(x, mean - std, mean + std, color=line.get_color(), alpha=0.2, linewidth=0)


def _style(ax: Any, title: str, xlabel: str, ylabel: str, ylim: tuple[float, float] | None = None) -> None:
    from matplotlib.ticker import MaxNLocator

    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.grid(alpha=0.3)


def _legend_below(ax: Any, title: str | None = None) -> None:
    """The axes' legend under its x label, outside the data."""
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=4, frameon=False, title=title,
              title_fontsize=8)


def _figure_legend(fig: Any, axes: Any) -> Any:
    """One legend under all panels with every label of ``axes`` once."""
    entries: dict[str, Any] = {}
    for ax in axes.flat:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            entries.setdefault(label, handle)
    return fig.legend(list(entries.values()), list(entries), loc="upper center", bbox_to_anchor=(0.5, 0.0),
                      ncol=min(len(entries), 6), fontsize=8, frameon=False)


def _save(fig: Any, path: Path, legend: Any = None) -> Path:
    """Write the figure as PNG, the legends outside the axes included."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    extra = None if legend is None else [legend, *(ax for ax in fig.axes)]  # None: every legend and axes
    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=110, bbox_inches="tight", bbox_extra_artists=extra))
    plt.close(fig)
    return path
