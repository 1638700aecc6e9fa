"""The documentation: a short front door, one README per package folder, and no link that leads nowhere."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FOLDERS = ("models", "validation", "pepper_sim", "vae", "evaluation", "experiments")
SETUP = [
    "```bash",
    "pip install -e . && pepper-imitate teach",
    'pip install -e ".[test,distributed]" && ruff check . && pytest -q',
    "```",
]
FENCE = re.compile(r"^```.*?^```", re.S | re.M)
INLINE_CODE = re.compile(r"`[^`\n]*`")
LINK = re.compile(r"!?\[[^\]\n]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
HEADING = re.compile(r"^#{1,6}\s+(.+?)\s*#*$", re.M)


def _docs() -> list[Path]:
    """Every README.md in the project's folders and every page in docs/, each once (pepper_sim/models is models/)."""
    found = {REPO / "README.md"}
    for top in (*FOLDERS, "docs", "benchmarks", "tests"):
        found.update((REPO / top).rglob("README.md"))
    found.update((REPO / "docs").glob("*.md"))
    return sorted({path.resolve() for path in found if path.is_file()})


def _prose(text: str) -> str:
    """The text without code blocks or inline code, where brackets are not links."""
    return INLINE_CODE.sub("", FENCE.sub("", text))


def _anchor(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, markup and punctuation dropped, spaces as hyphens."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading).replace("`", "").lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    return {_anchor(h) for h in HEADING.findall(FENCE.sub("", path.read_text()))}


def test_the_front_readme_fits_a_screen_and_a_half_and_opens_with_the_two_commands() -> None:
    lines = (REPO / "README.md").read_text().splitlines()
    assert len(lines) <= 150, f"README.md has {len(lines)} lines"
    assert lines[0].startswith("# ")
    body = [line for line in lines[1:] if line.strip()]
    assert body[: len(SETUP)] == SETUP


@pytest.mark.parametrize("folder", FOLDERS)
def test_each_package_folder_has_a_readme(folder: str) -> None:
    readme = REPO / folder / "README.md"
    assert readme.is_file() and readme.read_text().startswith("# ")


def test_the_front_readme_links_every_folder_readme_and_docs_page() -> None:
    targets = set(LINK.findall(_prose((REPO / "README.md").read_text())))
    wanted = {f"{folder}/README.md" for folder in FOLDERS}
    wanted |= {f"docs/{page.name}" for page in (REPO / "docs").glob("*.md")}
    assert wanted <= {target.split("#")[0] for target in targets}


@pytest.mark.parametrize("doc", _docs(), ids=lambda p: str(p.relative_to(REPO)))
def test_every_relative_link_and_image_resolves(doc: Path) -> None:
    broken = []
    for target in LINK.findall(_prose(doc.read_text())):
        if re.match(r"[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
            continue
        file, _, anchor = target.partition("#")
        dest = (doc.parent / file).resolve() if file else doc
        if not dest.exists() or (anchor and dest.suffix == ".md" and anchor not in _anchors(dest)):
            broken.append(target)
    assert not broken, f"{doc.relative_to(REPO)}: broken links {broken}"


@pytest.mark.parametrize("doc", _docs(), ids=lambda p: str(p.relative_to(REPO)))
def test_docs_cite_no_tickets_or_people(doc: Path) -> None:
    hits = re.findall(r"\b(?:issues?|tickets?|owner)\b(?:\s*#?\d+|\s+[A-Z]\b)?", doc.read_text(), re.I)
    assert not hits, f"{doc.relative_to(REPO)}: {hits}"
