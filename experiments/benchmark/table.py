"""A benchmark's outputs: benchmark.json (every run and the figures per strategy), benchmark.md and benchmark.html
(mean +- SD over seeds and orders), plots/ (each strategy's mean accuracy matrix by position in the order, and
average accuracy against experiences), all written atomically."""

from __future__ import annotations

import html
import statistics
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from experiments.benchmark.plan import BenchmarkPlan
from pepper_sim.files.atomic_io import write_json, write_text

# The table's columns: the figure's key and what the header says.
COLUMNS = {
    "final_average_accuracy": "final average accuracy",
    "forgetting": "forgetting",
    "backward_transfer": "backward transfer",
    "demos_per_class": "demos per class",
    "median_demos": "median demos",
    "reached": "target reached",
    "executed": "executed m",
    "safety_rate": "safety rate",
    "wall_s": "wall s",
    "peak_rss_mib": "peak MiB",
    "memory_kib": "memory KiB",
}


def _mean(values: list[Any]) -> float | None:
    vals = [float(v) for v in values if v is not None]
    return statistics.fmean(vals) if vals else None


def run_figures(result: dict[str, Any]) -> dict[str, float | None]:
    """One run's figures of the table's columns."""
    per_class = result["per_class"].values()
    demos = [c["demos"] for c in per_class]
    return {
        "final_average_accuracy": result["final_average_accuracy"],
        "forgetting": result["forgetting"],
        "backward_transfer": result["backward_transfer"],
        "demos_per_class": statistics.fmean(demos),
        "median_demos": statistics.median(demos),
        "reached": _mean([None if c["reached_target"] is None else float(c["reached_target"]) for c in per_class]),
        "executed": _mean([c["executed_medium"] for c in per_class]),
        "safety_rate": _mean([c["safety_rate"] for c in per_class]),
        "wall_s": result["wall_s"],
        "peak_rss_mib": result["peak_rss_mib"],
        "memory_kib": result["memory_bytes"] / 1024,
    }


def _stats(values: list[float | None]) -> dict[str, float | int | None]:
    vals = [v for v in values if v is not None]
    if not vals:
        return {"mean": None, "sd": None, "n": 0}
    return {"mean": statistics.fmean(vals), "sd": statistics.stdev(vals) if len(vals) > 1 else 0.0, "n": len(vals)}


def _json_matrix(m: np.ndarray) -> list[list[float | None]]:
    return [[None if np.isnan(v) else float(v) for v in row] for row in m]


def strategy_figures(results: list[dict[str, Any]]) -> dict[str, Any]:
    """One strategy's figures over its runs: mean, SD and count of every column, the average accuracy per
    experience (mean and SD), the accuracy matrix by position in the order (mean), per class demos and final medium
    robustness (means)."""
    figures = [run_figures(r) for r in results]
    curves = np.array([r["average_accuracy"] for r in results], dtype=float)
    matrices = np.array([[[np.nan if v is None else v for v in row] for row in r["accuracy_matrix"]]
                         for r in results], dtype=float)
    with warnings.catch_warnings():  # the cells above the diagonal are NaN in every run
        warnings.simplefilter("ignore", RuntimeWarning)
        mean_matrix = np.nanmean(matrices, axis=0)
    labels = list(dict.fromkeys(label for r in results for label in r["per_class"]))
    return {
        "runs": len(results),
        **{key: _stats([f[key] for f in figures]) for key in COLUMNS},
        "average_accuracy": {"mean": curves.mean(axis=0).tolist(), "sd": curves.std(axis=0).tolist()},
        "accuracy_matrix_by_position": _json_matrix(mean_matrix),
        "per_class": {label: {"demos": _mean([r["per_class"][label]["demos"] for r in results]),
                              "final_medium": _mean([r["per_class"][label]["final_medium"] for r in results])}
                      for label in labels},
    }


def _cell(stat: dict[str, Any]) -> str:
    return "-" if stat["mean"] is None else f"{stat['mean']:.2f} ± {stat['sd']:.2f}"


def markdown_table(per_strategy: dict[str, dict[str, Any]]) -> str:
    """The table: one row per strategy, mean ± SD over its runs (seeds x orders)."""
    lines = ["| strategy | runs | " + " | ".join(COLUMNS.values()) + " |", "|---|---:|" + "---:|" * len(COLUMNS)]
    for name, f in per_strategy.items():
        lines.append(f"| {name} | {f['runs']} | " + " | ".join(_cell(f[key]) for key in COLUMNS) + " |")
    return "\n".join(lines)


def html_page(plan: BenchmarkPlan, per_strategy: dict[str, dict[str, Any]], plots: dict[str, str]) -> str:
    """benchmark.html: the table and the plots."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in ("strategy", "runs", *COLUMNS.values()))
    rows = "".join(f"<tr><td>{html.escape(name)}</td><td>{f['runs']}</td>"
                   + "".join(f"<td>{html.escape(_cell(f[key]))}</td>" for key in COLUMNS) + "</tr>"
                   for name, f in per_strategy.items())
    images = "".join(f'<figure><img src="{html.escape(p)}" alt="{html.escape(k)}"><figcaption>{html.escape(k)}'
                     "</figcaption></figure>" for k, p in plots.items())
    title = (f"Benchmark: {', '.join(plan.classes)}; {len(plan.seeds)} seeds x {plan.orders} orders; mean ± SD "
             "over the runs")
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            "<style>table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 6px;text-align:right}"
            f"img{{max-width:45em}}</style></head><body><h1>{html.escape(title)}</h1><table><tr>{head}</tr>{rows}"
            f"</table>{images}</body></html>\n")


def write_plots(out: Path, per_strategy: dict[str, dict[str, Any]], n_classes: int) -> dict[str, str]:
    """plots/average_accuracy.png and plots/accuracy_matrix_<strategy>.png; returns {what: relative path}."""
    from evaluation.plots import plot_accuracy_matrix, plot_average_accuracy

    plots = {"average accuracy against experiences": "plots/average_accuracy.png"}
    plot_average_accuracy({s: f["average_accuracy"]["mean"] for s, f in per_strategy.items()},
                          out / plots["average accuracy against experiences"],
                          {s: f["average_accuracy"]["sd"] for s, f in per_strategy.items()})
    positions = [f"#{k + 1}" for k in range(n_classes)]
    for name, f in per_strategy.items():
        rel = f"plots/accuracy_matrix_{name}.png"
        matrix = np.array([[np.nan if v is None else v for v in row] for row in f["accuracy_matrix_by_position"]])
        plot_accuracy_matrix(matrix, positions, out / rel)
        plots[f"{name}: accuracy matrix by position in the order (mean)"] = rel
    return plots


def write_outputs(out: Path, plan: BenchmarkPlan, results: list[dict[str, Any]], meta: dict[str, Any]) -> dict:
    """benchmark.json, benchmark.md, benchmark.html and the plots of the finished ``results``; returns the JSON."""
    per_strategy = {s: strategy_figures([r for r in results if r["params"]["strategy"] == s])
                    for s in plan.strategies if any(r["params"]["strategy"] == s for r in results)}
    plots = write_plots(out, per_strategy, len(plan.classes)) if per_strategy else {}
    table = markdown_table(per_strategy)
    doc = {"plan": plan.to_dict(), **meta, "runs": len(results), "strategies": per_strategy, "table": table,
           "plots": plots, "results": results}
    write_json(out / "benchmark.json", doc)
    write_text(out / "benchmark.md", f"# Benchmark\n\nCurriculum {', '.join(plan.classes)}; seeds "
               f"{', '.join(map(str, plan.seeds))}; {plan.orders} class orders. Mean ± SD over the runs.\n\n{table}\n")
    write_text(out / "benchmark.html", html_page(plan, per_strategy, plots))
    return doc
