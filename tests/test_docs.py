"""docs/: every figure the README and docs/ quote is what its command prints today, and the
repository cites only itself.

docs/figures.py reruns each deterministic figure (timings are examples, never checked) and
compares it, with its volatile timing lines masked, with docs/figures/<name>.txt and with
the block quoted in every document. Code, tests and docs cite the contracts they keep by a
section of the contracts page (docs/contracts.md), and every section they cite exists.
"""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest
from conftest import REPO
from doc_figures import figures, slow_figure


@pytest.mark.parametrize("name", [name for name in figures.FIGURES
                                  if figures.FIGURES[name].deterministic and not slow_figure(name)])
def test_figure_is_what_its_command_prints(name):
    """The quick figures (the arms' are tests/test_docs_arms.py's, so that two workers share
    them: pytest-xdist gives each test module to one)."""
    assert figures.check([name]) == []


def test_every_quoted_figure_is_known_and_stored():
    quoted = figures.quoted_figures()
    assert quoted, "the documents quote no figure"
    assert set(quoted) <= set(figures.FIGURES)
    for name in quoted:
        assert (figures.FIGURE_DIR / f"{name}.txt").exists(), name


def test_readme_is_a_short_first_page():
    assert len((REPO / "README.md").read_text().splitlines()) <= 250


#: The contracts page every citation in the repository points at.
CONTRACTS = REPO / "docs" / "contracts.md"
#: The outside design page the repository once cited; a clone does not have it. Spelled in
#: two pieces so that this file does not mention it.
OUTSIDE_DESIGN = "DESIGN" + ".md"
#: A citation of a section (the page's path, a comma, the heading's text in double quotes) and a
#: link to one (the page's name, #, the heading's anchor); a comma after the page's name with no
#: quoted heading after it is a citation that names none.
_QUOTED_SECTION = re.compile(r'contracts\.md,\s*"([^"\n]+)"')
_UNQUOTED_SECTION = re.compile(r'contracts\.md,(?!\s*")')
_ANCHOR = re.compile(r"contracts\.md#([\w-]*)")


def _repository_files() -> list:
    """Every file of the repository: tracked, and new ones git does not ignore (not yet added)."""
    if shutil.which("git") is None or not (REPO / ".git").exists():
        pytest.skip("needs a git clone")
    listed = subprocess.run(["git", "-C", str(REPO), "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                            capture_output=True, check=True).stdout
    return sorted({REPO / name for name in listed.decode().split("\0") if name and (REPO / name).is_file()})


def _headings(markdown: str) -> list:
    """The headings of a Markdown page (outside fenced code), without their leading #s."""
    headings, fenced = [], False
    for line in markdown.splitlines():
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced and re.match(r"#{1,6} ", line):
            headings.append(line.lstrip("#").strip())
    return headings


def _anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation but - and _ dropped, spaces as -."""
    return re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")


def test_no_file_cites_the_outside_design_page():
    citing = [str(path.relative_to(REPO)) for path in _repository_files()
              if OUTSIDE_DESIGN.encode() in path.read_bytes()]
    assert citing == [], f"cite docs/contracts.md instead of {OUTSIDE_DESIGN}: {citing}"


def test_every_citation_of_the_contracts_names_one_of_its_headings():
    headings = _headings(CONTRACTS.read_text())
    assert len(set(headings)) == len(headings), "two headings of docs/contracts.md share a name"
    anchors = {_anchor(heading) for heading in headings}
    wrong, cited = [], 0
    for path in _repository_files():
        if path == CONTRACTS:  # its own text describes the citation forms with placeholders
            continue
        text = path.read_bytes().decode("utf-8", errors="replace")
        where = path.relative_to(REPO)
        for found in _QUOTED_SECTION.finditer(text):
            cited += 1
            if found.group(1) not in headings:
                wrong.append(f"{where}: no heading {found.group(1)!r}")
        for found in _UNQUOTED_SECTION.finditer(text):
            wrong.append(f"{where}: {text[found.start():found.start() + 40]!r} names no quoted heading")
        for found in _ANCHOR.finditer(text):
            cited += 1
            if found.group(1) not in anchors:
                wrong.append(f"{where}: no anchor #{found.group(1)}")
    assert cited > 0, "nothing cites docs/contracts.md"
    assert wrong == [], f"headings of docs/contracts.md: {headings}"
