"""``RUN/report.html``: one self-contained page per run (inline style, no scripts, relative links only).

It shows the summary tables with what every column means (a legend under them and a tooltip on each
header), the plots, the videos playing inline, the hints and the settings, so a run can be read in a browser
straight from its folder (or from a copy of it). A column that holds no value in any row is left out.
"""

from __future__ import annotations

import html
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pepper_sim.files.atomic_io import path_inside, write_text

PAGE_FILE = "report.html"
# Cells that hold no value: such a column is left out of the page.
EMPTY_CELLS = frozenset({"", "-", "n/a"})
_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1100px; padding: 0 1em; color: #222; }
h1 { font-size: 1.6em; } h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; font-size: 0.85em; max-width: 100%; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.45em; } th { background: #f3f3f3; cursor: help; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
dl.legend { font-size: 0.85em; display: grid; grid-template-columns: max-content 1fr; gap: 0.15em 1em; }
dl.legend dt { font-weight: 600; } dl.legend dd { margin: 0; color: #444; }
figure { display: inline-block; margin: 0.5em 1em 0.5em 0; } figcaption { font-size: 0.85em; color: #555; }
img, video { max-width: 100%; border: 1px solid #ddd; } pre { background: #f7f7f7; padding: 1em; overflow: auto; }
li { margin: 0.2em 0; }
"""


@dataclass
class ReportPage:
    """What one run shows: every path is relative to the run folder."""

    # Page title (the kind of run and its folder).
    title: str
    # (heading, markdown pipe table) pairs, in order.
    tables: list[tuple[str, str]] = field(default_factory=list)
    # (caption, relative path) of each plot.
    images: list[tuple[str, str]] = field(default_factory=list)
    # (caption, relative path) of each video.
    videos: list[tuple[str, str]] = field(default_factory=list)
    # One line per hint (what failed and why), under ``hints_heading``, after ``hints_note``.
    hints: list[str] = field(default_factory=list)
    hints_heading: str = "Failure hints"
    hints_note: str = ""
    # What each table column means: header text -> one sentence (the legend and the headers' tooltips).
    legend: dict[str, str] = field(default_factory=dict)
    # The run's settings, shown as JSON.
    settings: dict[str, Any] = field(default_factory=dict)
    # Free text under the title (what the numbers mean).
    notes: str = ""


def table_columns(text: str) -> tuple[list[str], list[list[str]]] | None:
    """A markdown pipe table's header and body rows without the columns that are empty in every row; None when
    ``text`` is no table."""
    rows = [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in text.strip().splitlines() if line.strip().startswith("|")]
    if len(rows) < 2:
        return None
    head, body = rows[0], rows[2:]
    keep = [j for j in range(len(head)) if j == 0 or any(row[j] not in EMPTY_CELLS for row in body)]
    return [head[j] for j in keep], [[row[j] for j in keep] for row in body]


def markdown_table(text: str, legend: dict[str, str] | None = None) -> str:
    """A markdown pipe table (header, separator, rows) as an HTML table: columns empty in every row left out,
    number cells right-aligned, each header's meaning from ``legend`` as its tooltip."""
    table = table_columns(text)
    if table is None:
        return f"<pre>{html.escape(text)}</pre>"
    head, body = table
    legend = legend or {}
    out = ["<table><thead><tr>"]
    out += [f"<th title='{html.escape(legend[c], quote=True)}'>{html.escape(c)}</th>" if c in legend
            else f"<th>{html.escape(c)}</th>" for c in head]
    out.append("</tr></thead><tbody>")
    for cells in body:
        out.append("<tr>" + "".join(
            f'<td class="num">{html.escape(c)}</td>' if c[:1].isdigit() else f"<td>{html.escape(c)}</td>"
            for c in cells) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def legend_groups(headers: list[str], legend: dict[str, str]) -> list[tuple[list[str], str]]:
    """(headers, meaning) for each of ``headers`` that ``legend`` explains; neighbouring headers with the same
    meaning share one entry (e.g. S5, S10)."""
    groups: list[tuple[list[str], str]] = []
    for h in dict.fromkeys(headers):
        if h not in legend:
            continue
        if groups and groups[-1][1] == legend[h]:
            groups[-1][0].append(h)
        else:
            groups.append(([h], legend[h]))
    return groups


def legend_list(headers: list[str], legend: dict[str, str]) -> str:
    """The meaning of each of ``headers`` that ``legend`` explains, as a definition list."""
    groups = legend_groups(headers, legend)
    if not groups:
        return ""
    return ("<dl class='legend'>" + "".join(f"<dt>{html.escape(', '.join(terms))}</dt><dd>{html.escape(meaning)}</dd>"
                                            for terms, meaning in groups) + "</dl>")


def _link(run_dir: Path, rel: str) -> str:
    """A relative link that stays inside the run folder and names a file that exists."""
    path = path_inside(run_dir, rel)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: linked from {PAGE_FILE} but missing")
    return html.escape(Path(os.path.relpath(path, run_dir.resolve())).as_posix(), quote=True)


def render(page: ReportPage, run_dir: Path) -> str:
    """The page's HTML; every linked file is checked to exist inside ``run_dir``."""
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(page.title)}</title>",
             f"<style>{_STYLE}</style></head><body><h1>{html.escape(page.title)}</h1>"]
    if page.notes:
        parts.append(f"<p>{html.escape(page.notes)}</p>")
    for heading, table in page.tables:
        shown = table_columns(table)
        parts.append(f"<h2>{html.escape(heading)}</h2><section>{markdown_table(table, page.legend)}"
                     f"{legend_list(shown[0] if shown else [], page.legend)}</section>")
    if page.hints or page.hints_note:
        parts.append(f"<h2>{html.escape(page.hints_heading)}</h2>")
        if page.hints_note:
            parts.append(f"<p>{html.escape(page.hints_note)}</p>")
        if page.hints:
            parts.append("<ul class='hints'>" + "".join(f"<li>{html.escape(h)}</li>" for h in page.hints) + "</ul>")
    if page.images:
        parts.append("<h2>Plots</h2>")
        parts += [f"<figure><img src='{_link(run_dir, rel)}' alt='{html.escape(cap, quote=True)}'>"
                  f"<figcaption>{html.escape(cap)}</figcaption></figure>" for cap, rel in page.images]
    if page.videos:
        parts.append("<h2>Videos</h2>")
        parts += [f"<figure><video src='{_link(run_dir, rel)}' controls loop muted autoplay playsinline></video>"
                  f"<figcaption>{html.escape(cap)}</figcaption></figure>" for cap, rel in page.videos]
    if page.settings:
        text = json.dumps(page.settings, indent=2, sort_keys=True, default=str)
        parts.append(f"<h2>Settings</h2><pre>{html.escape(text)}</pre>")
    parts.append("</body></html>\n")
    return "".join(parts)


def write_report_page(run_dir: str | os.PathLike[str], page: ReportPage) -> Path:
    """Write ``RUN/report.html`` atomically; returns its path."""
    run_dir = Path(run_dir)
    return write_text(run_dir / PAGE_FILE, render(page, run_dir))
