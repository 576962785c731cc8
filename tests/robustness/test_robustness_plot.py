"""The region analysis's figures (ctgen.robustness.plot): the margin plot's zoom is about the
exact end, where the exact margin crosses zero, on an axis of the exact margin's own size."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ctgen.robustness import plot  # noqa: E402


def _entry(high: float, holds: bool) -> dict:
    return {"exact": {"interval": [0.0, high], "holds_to_range_end": [True, holds]}}


def test_the_crossing_is_the_exact_end_short_of_the_range():
    assert plot.exact_crossing(_entry(4.35, False)) == 4.35
    assert plot.exact_crossing(_entry(20.0, True)) is None


def test_the_zoom_frames_the_crossing_on_the_exact_margins_scale():
    """Margins like the Puma's: the exact one crosses zero at 5.9 kg within a few 1/s, the
    sufficient ones run to 200; the zoomed axis holds the crossing and the exact margin only."""
    values = np.linspace(0, 20, 201)
    margins = {"exact": (values - 5.9) / 3, "radius": 200 * (1 - np.exp(-values / 3)),
               "rigorous": 205 * (1 - np.exp(-values / 3))}
    fig, panel = plt.subplots()
    for curve in margins.values():
        panel.plot(values, curve)
    plot.zoom_on(panel, values, margins, 5.9)
    low, high = panel.get_xlim()
    bottom, top = panel.get_ylim()
    plt.close(fig)
    assert low < 5.9 < high and high - low < 5
    inside = (values >= low) & (values <= high)
    assert bottom <= margins["exact"][inside].min() and top >= margins["exact"][inside].max()
    assert bottom < 0 < top and top < 10  # not the sufficient margins' 200
