"""report.html: each column explained (tooltip and legend), columns without any value left out, links checked."""

from __future__ import annotations

from pathlib import Path

import pytest

from evaluation.report_page import ReportPage, legend_groups, markdown_table, render, table_columns

TABLE = """| class | S5 | S10 | robustness | note |
|---|---:|---:|---:|---|
| wave | 0.79 | - | 0.99 | n/a |
| fly | - | - | 0.97 | - |"""
LEGEND = {"class": "the class", "S5": "Sk = after k", "S10": "Sk = after k", "robustness": "pass rate"}


def test_columns_without_a_value_in_any_row_are_left_out() -> None:
    head, body = table_columns(TABLE)
    assert head == ["class", "S5", "robustness"]
    assert body == [["wave", "0.79", "0.99"], ["fly", "-", "0.97"]]
    assert table_columns("no table here") is None


def test_each_header_carries_its_meaning_and_neighbours_with_one_meaning_share_an_entry() -> None:
    html = markdown_table(TABLE, LEGEND)
    assert "<th title='pass rate'>robustness</th>" in html and ">S10<" not in html and ">note<" not in html
    assert legend_groups(["class", "S5", "S10", "robustness", "note"], LEGEND) == [
        (["class"], "the class"), (["S5", "S10"], "Sk = after k"), (["robustness"], "pass rate")]


def test_the_page_shows_the_legend_of_the_shown_columns_and_the_hints_with_their_note(tmp_path: Path) -> None:
    page = ReportPage(title="t", tables=[("Summary", TABLE)], legend=LEGEND, hints=["fly: left elbow SD too low"],
                      hints_heading="Failure hints", hints_note="Why fly is below its target:")
    text = render(page, tmp_path)
    assert "<dt>S5</dt><dd>Sk = after k</dd>" in text and "<dt>S5, S10</dt>" not in text  # S10 is not shown
    assert "<p>Why fly is below its target:</p><ul class='hints'><li>fly: left elbow SD too low</li></ul>" in text
    assert "Failure hints" not in render(ReportPage(title="t"), tmp_path)  # no hints, no note: no section


def test_a_linked_file_must_exist_inside_the_run_folder(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="missing"):
        render(ReportPage(title="t", images=[("curves", "plots/missing.png")]), tmp_path)
