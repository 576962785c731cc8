"""docs/figures.py loaded for the tests of the documents' figures (tests/test_docs.py and
tests/test_docs_arms.py), imported like conftest's helpers: ``from doc_figures import figures``."""

from __future__ import annotations

import importlib.util
import sys

from conftest import REPO

_spec = importlib.util.spec_from_file_location("docs_figures", REPO / "docs" / "figures.py")
figures = importlib.util.module_from_spec(_spec)
sys.modules["docs_figures"] = figures  # its dataclasses look their module up there
_spec.loader.exec_module(figures)

#: Figures that compile a 6- or 7-joint arm or sweep for half a minute: behind the slow marker.
SLOW = ("pinocchio", "fine", "panda", "puma", "ur5")


def slow_figure(name: str) -> bool:
    """Whether figure ``name`` is one of the slow ones (SLOW)."""
    return any(word in name for word in SLOW)
