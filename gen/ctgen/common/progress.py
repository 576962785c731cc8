"""Common, progress: how every verb shows a step that takes more than a moment.

One library for all (tqdm, on standard error), drawn only when standard error is a
terminal and the verb was not given ``--quiet`` (:func:`set_quiet`), so that logs, pipes and
the tests see the same output as before. Two shapes:

- :func:`bar` for work that is counted (sweep points, simulations, optimiser iterations):
  a bar with a rate and an estimate of the time left;
- :func:`stage` for one step that is not (deriving, compiling, a solver call): the step's
  name and the time spent so far, redrawn twice a second by a thread until the step ends.

Both leave nothing on the terminal when they end (``leave=False``): the verb's own output
is what stays.
"""

from __future__ import annotations

import os
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

#: How often a stage's elapsed time is redrawn (s).
REFRESH_PERIOD = 0.5
#: Columns and rows assumed of a terminal that reports no size.
FALLBACK_SIZE = (100, 24)

_settings = {"quiet": False}


def set_quiet(quiet: bool) -> None:
    """``--quiet``: no progress at all, terminal or not (the process-wide setting)."""
    _settings["quiet"] = bool(quiet)


def enabled() -> bool:
    """Whether progress is drawn: standard error is a terminal and not ``--quiet``."""
    return not _settings["quiet"] and sys.stderr.isatty()


def _size() -> dict:
    """tqdm's ``ncols`` and ``nrows``: the terminal's, or FALLBACK_SIZE where it reports none
    (a pseudo-terminal nobody sized: tqdm then hides every bar as below the screen)."""
    try:
        columns, rows = os.get_terminal_size(sys.stderr.fileno())
    except OSError:
        columns = rows = 0
    return {"ncols": columns or FALLBACK_SIZE[0], "nrows": rows or FALLBACK_SIZE[1]}


def bar(label: str, total: int | None, unit: str = "it"):
    """A counted bar on standard error (a tqdm, a context manager; ``update(k)`` as work is
    done), disabled unless :func:`enabled`."""
    from tqdm import tqdm  # here: ctgen's command line imports this module before any verb

    return tqdm(total=total, desc=label, unit=unit, unit_scale=True, leave=False, file=sys.stderr,
                disable=not enabled(), **(_size() if enabled() else {}))


@contextmanager
def stage(label: str) -> Iterator[None]:
    """One uncounted step: ``label`` and the seconds spent, redrawn every REFRESH_PERIOD
    until the block ends (nothing when not :func:`enabled`)."""
    if not enabled():
        yield
        return
    from tqdm import tqdm

    shown = tqdm(total=None, desc=label, leave=False, file=sys.stderr, bar_format="{desc} ... {elapsed}",
                 **_size())
    done = threading.Event()

    def redraw() -> None:
        while not done.wait(REFRESH_PERIOD):
            shown.refresh()

    thread = threading.Thread(target=redraw, name="ctgen-progress", daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()
        shown.close()
