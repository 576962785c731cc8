"""docs/: the figures of the 6- and 7-joint arms and the long sweeps are what their commands
print today (tests/test_docs.py checks the others; the two modules run on two workers)."""

from __future__ import annotations

import pytest
from doc_figures import figures, slow_figure


@pytest.mark.slow
@pytest.mark.parametrize("name", [name for name in figures.FIGURES
                                  if figures.FIGURES[name].deterministic and slow_figure(name)])
def test_figure_is_what_its_command_prints(name):
    assert figures.check([name]) == []
