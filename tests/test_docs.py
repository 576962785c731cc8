"""docs/: every figure the README and docs/ quote is what its command prints today.

docs/figures.py reruns each deterministic figure (timings are examples, never checked) and
compares it, with its volatile timing lines masked, with docs/figures/<name>.txt and with
the block quoted in every document.
"""

from __future__ import annotations

import importlib.util
import sys

import pytest
from conftest import REPO

_spec = importlib.util.spec_from_file_location("docs_figures", REPO / "docs" / "figures.py")
figures = importlib.util.module_from_spec(_spec)
sys.modules["docs_figures"] = figures  # its dataclasses look their module up there
_spec.loader.exec_module(figures)

#: Figures that compile a 6- or 7-joint arm or sweep for half a minute: behind the slow marker.
SLOW = ("pinocchio", "fine", "panda", "puma", "ur5")


def _checked() -> list:
    return [pytest.param(name, marks=[pytest.mark.slow] if any(word in name for word in SLOW) else [], id=name)
            for name, figure in figures.FIGURES.items() if figure.deterministic]


@pytest.mark.parametrize("name", _checked())
def test_figure_is_what_its_command_prints(name):
    assert figures.check([name]) == []


def test_every_quoted_figure_is_known_and_stored():
    quoted = figures.quoted_figures()
    assert quoted, "the documents quote no figure"
    assert set(quoted) <= set(figures.FIGURES)
    for name in quoted:
        assert (figures.FIGURE_DIR / f"{name}.txt").exists(), name


def test_readme_is_a_short_first_page():
    assert len((REPO / "README.md").read_text().splitlines()) <= 250
