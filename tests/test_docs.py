"""The documentation: a short front door, one README per package folder, no link that leads nowhere, and layout
tables and figures that say what the code does."""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import numpy as np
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


PROJECT = ("pepper_sim", "vae", "evaluation", "experiments")
CODE_NAME = re.compile(r"`([A-Za-z_][\w.]*)/?`")


def _imports(package: Path) -> dict[Path, set[str]]:
    """Every module each .py file under ``package`` imports, absolute and dotted, lazy and TYPE_CHECKING ones too."""
    found = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(REPO).with_suffix("").parts)
        here = parts[:-1]  # the package a module or an __init__ belongs to
        names = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                if node.level:  # relative: resolved against the file's package
                    base = here[: len(here) - node.level + 1]
                    names.add(".".join([*base, *([node.module] if node.module else [])]))
                else:
                    names.add(node.module)
        found[path] = names
    return found


def _table(text: str, first_header: str) -> dict[str, list[str]]:
    """The rows of the markdown table whose first header is ``first_header``: first cell -> the other cells."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"| {first_header} |"))
    rows = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        rows[cells[0]] = cells[1:]
    return rows


def _claimed(cell: str) -> set[str]:
    return set(CODE_NAME.findall(cell))


def _third_party(names: set[str]) -> set[str]:
    tops = {name.split(".")[0] for name in names}
    return {top for top in tops if top not in sys.stdlib_module_names and top not in PROJECT}


def test_the_front_layout_table_names_what_each_package_imports() -> None:
    rows = _table((REPO / "README.md").read_text(), "path")
    for package in PROJECT:
        cell = rows[f"`{package}/`"][-1]
        if cell == "everything":
            continue
        imported = set().union(*_imports(REPO / package).values())
        tops = {name.split(".")[0] for name in imported} - {package}
        project = tops & set(PROJECT)
        assert project <= _claimed(cell), f"{package} imports {sorted(project - _claimed(cell))}, not in the table"
        assert _third_party(imported) == _claimed(cell) - set(PROJECT), (
            f"{package}: the code imports {sorted(_third_party(imported))}, the table says {cell}")


def test_the_pepper_sim_layers_import_one_way_as_their_table_says() -> None:
    rows = _table((REPO / "pepper_sim" / "README.md").read_text(), "layer")
    order = [CODE_NAME.fullmatch(first).group(1) for first in rows]
    on_disk = {p.name for p in (REPO / "pepper_sim").iterdir() if (p / "__init__.py").is_file()}
    assert set(order) == on_disk, f"the table lists {order}, the package has {sorted(on_disk)}"
    for k, layer in enumerate(order):
        _, project_cell, third_cell = rows[f"`{layer}/`"]
        allowed = _claimed(project_cell)
        assert allowed <= set(order[:k]), f"{layer} may import only layers above it, the table says {project_cell}"
        imported = set().union(*_imports(REPO / "pepper_sim" / layer).values())
        layers = {name.split(".")[1] for name in imported if name.startswith("pepper_sim.")} - {layer, "errors"}
        assert layers <= allowed, f"pepper_sim/{layer} imports {sorted(layers - allowed)}, not in its table row"
        assert _third_party(imported) == _claimed(third_cell), (
            f"pepper_sim/{layer}: the code imports {sorted(_third_party(imported))}, the table says {third_cell}")


def test_the_planar_range_in_the_readme_is_what_the_code_computes() -> None:
    from pepper_sim.retarget.frontal import planar_range_deg
    from pepper_sim.sim.safety import SafetyLimits

    text = " ".join((REPO / "pepper_sim" / "README.md").read_text().split())
    found = re.search(r"shoulders ([\d.]+)\.\.([\d.]+) deg, bends ([\d.]+)\.\.([\d.]+) deg", text)
    assert found, "pepper_sim/README.md lost the planar range"
    limits = SafetyLimits.from_urdf()
    box = np.abs(planar_range_deg(limits.low, limits.high))
    for figure, value in zip(found.groups(), [*np.sort(box[0]), *np.sort(box[1])], strict=True):
        decimals = len(figure.partition(".")[2])
        assert float(figure) == round(float(value), decimals), (figure, value)
