"""`reproduce` on a reduced setting (fewer values, 5 demos, 2 seeds): outputs' structure and values' sanity."""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

import imageio.v3 as iio
import pytest

from experiments.cli import main
from experiments.grid.table import result_path
from vae.config import resolve

CLASS_SPECIFIC_LATENT = resolve("class-specific")[0].latent_dim
REDUCED = """\
level: medium
demos: 5
experiments:
  table1: {base: {strategy: class-specific, classes: [dance]}, grid: {train.batch_size: [1, 5]}}
  fig4_optimizer: {base: {strategy: class-specific, classes: [dance]}, grid: {train.optimizer: [adam, sgd]}}
  fig4_latent: {base: {strategy: class-specific, classes: [dance]}, grid: {model.latent_dim: [8, LATENT]}}
  fig5: {base: {strategy: class-specific}, grid: {classes: [[dance], [fly]]}}
  fig6: {base: {classes: [dance, fly]}, grid: {strategy: [naive, replay-continuous]}}
""".replace("LATENT", str(CLASS_SPECIFIC_LATENT))  # the default latent size: the same trial as Table I's batch 1


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory: pytest.TempPathFactory, icdl_dir: Path) -> Path:
    root = tmp_path_factory.mktemp("reproduce")
    config = root / "reduced.yaml"
    config.write_text(REDUCED)
    out = root / "out"
    args = ["reproduce", "--seeds", "2", "--config", str(config), "--data", str(icdl_dir), "--workers", "2",
            "--out", str(out)]
    assert main(args) == 0
    return out


def test_outputs_exist_and_figures_decode(reproduced: Path) -> None:
    for name in ("reproduction.json", "table1.md", "paper_comparison.md", "results.csv", "results.json"):
        assert (reproduced / name).is_file(), name
    for name in ("fig4.png", "fig5.png", "fig6.png", "tradeoff.png"):
        image = iio.imread(reproduced / name)
        assert image.ndim == 3 and image.shape[0] > 200 and image.shape[1] > 400
        assert image[..., :3].std() > 5  # not a blank canvas


def test_the_report_page_shows_table_i_and_every_figure(reproduced: Path, tmp_path: Path) -> None:
    from tests.helpers.browser import check_report_page

    state = check_report_page(reproduced / "report.html", tmp_path / "page.png",
                              images=["fig4.png", "fig5.png", "fig6.png", "tradeoff.png"])
    assert state["tables"] == [1 + 3 * 2 + 1]  # header, 3 metrics x 2 batch sizes, the paper's code
    # every claim of the paper is listed with its verdict, as in paper_comparison.md
    text = (reproduced / "paper_comparison.md").read_text()
    verdicts = ("holds: ", "better than the paper: ", "differs: ")
    assert state["hints"] and all(h.startswith(verdicts) for h in state["hints"])
    assert all(f"- {h}" in text for h in state["hints"])


def test_shared_trials_run_once(reproduced: Path) -> None:
    doc = json.loads((reproduced / "reproduction.json").read_text())
    # distinct configs: batch 1 (= adam = latent 12 = fig5 dance), batch 5, sgd, latent 8, fly, naive, replay
    assert doc["trials"] == 7 * 2 and doc["seeds"] == 2
    assert len(json.loads((reproduced / "results.json").read_text())["rows"]) == 14


def test_aggregates_are_the_seeds_mean_and_sd(reproduced: Path) -> None:
    doc = json.loads((reproduced / "reproduction.json").read_text())
    exps = doc["experiments"]
    assert set(exps) == {"table1", "fig4_optimizer", "fig4_latent", "fig5", "fig6"}
    assert list(exps["table1"]["values"]) == ["1", "5"] and exps["table1"]["axis"] == "train.batch_size"
    assert list(exps["fig5"]["values"]) == ["dance", "fly"]
    # recompute Table I's batch-1 S5 robustness from the stored trial results
    rows = json.loads((reproduced / "results.json").read_text())["rows"]
    batch1 = [r for r in rows if r["strategy"] == "class-specific" and r["classes"] == "dance"
              and r["train.batch_size"] == 1 and r["train.optimizer"] == "adam"
              and r["model.latent_dim"] == CLASS_SPECIFIC_LATENT]
    assert sorted(r["seed"] for r in batch1) == [0, 1]
    values = []
    for r in batch1:
        result = json.loads(result_path(reproduced, r["trial_id"]).read_text())
        values.append(result["summary"]["per_class"]["dance"]["S5"]["robustness"]["medium"])
    point = exps["table1"]["values"]["1"]["classes"]["dance"]["points"]["S5"]["robustness"]["medium"]
    assert point["mean"] == pytest.approx(statistics.fmean(values))
    assert point["std"] == pytest.approx(statistics.pstdev(values)) and point["n"] == 2
    assert exps["table1"]["values"]["1"]["classes"]["dance"]["points"]["S10"] is None  # only 5 demos


def test_values_are_sane(reproduced: Path) -> None:
    exps = json.loads((reproduced / "reproduction.json").read_text())["experiments"]
    for exp in exps.values():
        for agg in exp["values"].values():
            assert agg["seeds"] == [0, 1]
            for cls in agg["classes"].values():
                curve = cls["curve"]
                for level in ("difficult", "medium", "easy"):
                    means = curve["robustness"][level]["mean"]
                    assert len(means) == len(curve["x"]) and all(0.0 <= m <= 1.0 for m in means)
                    assert all(0.0 <= s <= 0.5 for s in curve["robustness"][level]["std"])
                # tolerance only widens the intervals: easy >= medium >= difficult, row by row
                rob = curve["robustness"]
                assert all(e >= m >= d for e, m, d in zip(rob["easy"]["mean"], rob["medium"]["mean"],
                                                          rob["difficult"]["mean"], strict=True))
                assert all(math.isfinite(v) for v in curve["test_loss"]["mean"])  # an NLL may be negative
    # class-specific runs: one row per demo; the second class of Fig. 6 joins after the first's 5 demos
    assert exps["fig5"]["values"]["fly"]["classes"]["fly"]["curve"]["x"] == [1, 2, 3, 4, 5]
    naive = exps["fig6"]["values"]["naive"]["classes"]
    assert naive["dance"]["curve"]["x"] == list(range(1, 11)) and naive["fly"]["curve"]["x"] == list(range(6, 11))
    assert naive["dance"]["end"] == 5 and naive["fly"]["end"] == 10


def test_tradeoff_spans_the_template_to_the_varied_samples(reproduced: Path) -> None:
    doc = json.loads((reproduced / "reproduction.json").read_text())["tradeoff"]
    assert doc["temperatures"][0] == 0.0 and set(doc["strategies"]) == {"class-specific", "replay-continuous"}
    for curve in doc["strategies"].values():
        div = curve["diversity"]
        assert div[0] < 0.1 < div[-1]  # temperature 0 draws the class template; the spread grows with T
        assert all(0.0 <= r <= 1.0 for r in curve["robustness"])
    # the test demos of dance and fly against intervals fit on 5 training demos: measured 0.05, 1.09
    real = doc["real"]
    assert real["robustness"] == pytest.approx(0.05) and real["diversity"] == pytest.approx(1.09, abs=0.01)


def test_paper_comparison_puts_the_papers_numbers_beside_ours(reproduced: Path) -> None:
    text = (reproduced / "paper_comparison.md").read_text()
    for heading in ("## Table I", "## Fig. 4 (left)", "## Fig. 4 (right)", "## Fig. 5", "## Fig. 6",
                    "## Differences that stay"):
        assert heading in text
    assert "(0.78)" in text and "(0.79)" in text  # Table I's S10 batch-1 and S20 batch-5 robustness
    assert "the paper's code run here | 0.28 | 0.33 | 0.47 | 0.64" in text
    assert "2 seed(s)" in text and "5 training demonstrations per class" in text
    table1 = (reproduced / "table1.md").read_text().splitlines()
    assert len(table1) == 2 + 2 * 3 and table1[2].startswith("| 1 | Class success | ")
