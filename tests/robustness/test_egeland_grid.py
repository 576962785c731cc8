"""Egeland's analysis, the grid guard: a velocity grid whose sweeps would take more than
MAX_SWEEP_SECONDS is scaled down to the largest that fits, with one line saying so; an
--angle-step too fine for any grid is refused, naming the step that fits."""

from __future__ import annotations

import re

import pytest

from ctgen.common.errors import UsageError
from ctgen.robustness import egeland

#: Configurations of the two default sweeps (1 deg from 30 to 150 and from -60 to 60).
DEFAULT_ANGLES = 242


def _settings(n: int, grid: int = 5, step: float = 1.0) -> egeland.Settings:
    return egeland.make_settings(n, [100.0], [20.0], velocity_grid=grid, angle_step=step)


def _fits(n: int, angles: int, grid: int) -> bool:
    return egeland.sweep_seconds(n, angles * grid ** n) <= egeland.MAX_SWEEP_SECONDS


@pytest.mark.parametrize("n,grid", [(3, 5), (3, 11), (7, 3)])
def test_grids_that_fit_are_kept_silently(n, grid):
    settings = _settings(n, grid)
    assert settings.velocity_grid == grid and settings.grid_note == ""


@pytest.mark.parametrize("n,grid,kept", [(7, 5, 3), (6, 5, 4), (3, 50, 34)])
def test_a_grid_that_would_take_too_long_is_scaled_to_the_largest_that_fits(n, grid, kept):
    settings = _settings(n, grid)
    assert settings.velocity_grid == kept
    assert _fits(n, DEFAULT_ANGLES, kept) and not _fits(n, DEFAULT_ANGLES, kept + 1)
    note = settings.grid_note
    assert note.startswith(f"velocity grid scaled down: --velocity-grid {grid} on {n} joints")
    assert f"sweeping {kept}^{n} velocities instead" in note and "\n" not in note


def test_the_estimate_grows_with_the_points_and_the_joints():
    assert egeland.sweep_seconds(3, 2e6) == pytest.approx(2 * egeland.sweep_seconds(3, 1e6))
    # the Panda's default 5^7 grid: about 24 minutes by the estimate
    assert egeland.sweep_seconds(7, DEFAULT_ANGLES * 5 ** 7) / 60 == pytest.approx(24, abs=1)


def test_a_step_too_fine_for_any_grid_is_refused_naming_a_step_that_fits():
    with pytest.raises(UsageError, match="--angle-step") as raised:
        _settings(7, 2, 0.02)
    suggested = float(re.search(r"take --angle-step ([0-9.]+) or more", str(raised.value)).group(1))
    assert _settings(7, 2, suggested).velocity_grid == 2


def test_the_point_cap_is_still_refused_first():
    with pytest.raises(UsageError, match="at most 5e\\+07"):
        _settings(3, 100)


def test_the_summary_and_json_carry_the_note():
    """The note is the summary's third line (what a grid guard prints), and in the JSON."""
    from ctgen import spec

    settings = _settings(3, 2, 30.0)
    result = egeland.analyse(spec.load("egeland3c"), settings, ((0, 0),), ((1, 2), (2, 1)))
    assert result["compensation_error"]["velocity_grid_note"] == ""
    plain = egeland.summary(result).splitlines()
    result["compensation_error"]["velocity_grid_note"] = _settings(7).grid_note
    noted = egeland.summary(result).splitlines()
    assert noted[2] == _settings(7).grid_note and noted[:2] + noted[3:] == plain
