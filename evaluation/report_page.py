"""``RUN/report.html``: one self-contained page per run (inline style, no scripts, relative links only).

It shows the summary tables, the plots, the videos playing inline, the failure hints and the settings,
so a run can be read in a browser straight from its folder (or from a copy of it).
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
_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1100px; color: #222; }
h1 { font-size: 1.6em; } h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; font-size: 0.9em; } th, td { border: 1px solid #ccc; padding: 0.3em 0.6em; }
th { background: #f3f3f3; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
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
    # One line per failure hint.
    hints: list[str] = field(default_factory=list)
    # The run's settings, shown as JSON.
    settings: dict[str, Any] = field(default_factory=dict)
    # Free text under the title (what the numbers mean).
    notes: str = ""


def markdown_table(text: str) -> str:
    """A markdown pipe table (header, separator, rows) as an HTML table; number cells right-aligned."""
    rows = [line.strip().strip("|").split("|") for line in text.strip().splitlines() if line.strip().startswith("|")]
    if len(rows) < 2:
        return f"<pre>{html.escape(text)}</pre>"
    head, body = rows[0], rows[2:]
    out = ["<table><thead><tr>", *(f"<th>{html.escape(c.strip())}</th>" for c in head), "</tr></thead><tbody>"]
    for row in body:
        cells = [c.strip() for c in row]
        out.append("<tr>" + "".join(
            f'<td class="num">{html.escape(c)}</td>' if c[:1].isdigit() else f"<td>{html.escape(c)}</td>"
            for c in cells) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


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
        parts.append(f"<h2>{html.escape(heading)}</h2>{markdown_table(table)}")
    if page.hints:
        parts.append("<h2>Failure hints</h2><ul>" + "".join(f"<li>{html.escape(h)}</li>" for h in page.hints)
                     + "</ul>")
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
