"""Excitation trajectories: at rest at both ends, within the limits, better conditioned than
the start, and the CSV the simulator's --trajectory csv reads."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import UR5, assert_input_error, robot_data

from ctgen import commands, spec
from ctgen.identify import excitation

#: Derivatives and limits off the optimisation grid are checked on this many instants.
FINE_POINTS = 20001


def grid_overshoot(next_derivative: np.ndarray, period: float) -> np.ndarray:
    """How far a smooth f may pass a limit it meets at the optimisation grid's instants:
    the error of linear interpolation, (grid step)^2 / 8 times max |f''|, per joint."""
    step = period / excitation.GRID_POINTS
    return step**2 / 8 * np.abs(next_derivative).max(axis=0)


@pytest.fixture(scope="module")
def planar2_excitation():
    return excitation.optimise(spec.load("planar2"), excitation.Settings(iterations=30))


def test_starts_and_ends_at_rest(planar2_excitation):
    q, dq, ddq = planar2_excitation.sample(np.array([0.0, planar2_excitation.period]))
    assert np.allclose(dq, 0, atol=1e-12) and np.allclose(ddq, 0, atol=1e-12)
    assert np.allclose(q[0], q[1], atol=1e-12)  # periodic: back where it started


def test_derivatives_are_consistent(planar2_excitation):
    """dq and ddq are the time derivatives of q (central differences)."""
    t = np.linspace(0.3, 9.0, 40)
    step = 1e-5
    q_plus, dq_plus, _ = planar2_excitation.sample(t + step)
    q_minus, dq_minus, _ = planar2_excitation.sample(t - step)
    _, dq, ddq = planar2_excitation.sample(t)
    assert np.allclose((q_plus - q_minus) / (2 * step), dq, atol=1e-7)
    assert np.allclose((dq_plus - dq_minus) / (2 * step), ddq, atol=1e-6)


def test_stays_within_the_bounds_and_improves_the_condition_number(planar2_excitation):
    robot = spec.load("planar2")
    lower, upper, speed, accel = excitation.bounds(robot, excitation.Settings())
    # the limits are linear constraints at the grid's instants (SLSQP's result is kept only
    # if it meets them to 1e-9); between them the trajectory may pass them by the
    # interpolation error, from its next derivative (jerk and snap by central differences)
    period = planar2_excitation.period
    t = np.linspace(0, period, FINE_POINTS)
    q, dq, ddq = planar2_excitation.sample(t)
    jerk = np.gradient(ddq, t, axis=0)
    snap = np.gradient(jerk, t, axis=0)
    on_grid = 1e-9 * np.maximum(np.abs(lower), np.abs(upper))
    q_slack = grid_overshoot(ddq, period) + on_grid
    assert np.all(q >= lower - q_slack) and np.all(q <= upper + q_slack)
    assert np.all(np.abs(dq) <= speed * (1 + 1e-9) + grid_overshoot(jerk, period))
    assert np.all(np.abs(ddq) <= accel * (1 + 1e-9) + grid_overshoot(snap, period))
    assert planar2_excitation.condition_number < planar2_excitation.start_condition_number


def test_urdf_limits_bound_the_trajectory():
    robot = spec.load(robot_data(UR5))
    lower, upper, speed, _ = excitation.bounds(robot, excitation.Settings(q_max=0.5))
    assert np.all(upper - lower <= 1.0 + 1e-12)
    assert np.allclose(speed, [j.velocity for j in robot.joints])


def test_excite_writes_the_trajectory_csv(tmp_path, capsys):
    out = tmp_path / "traj.csv"
    assert commands.main(["excite", "planar2", "--iterations", "5", "--period", "2", "--dt", "0.01",
                          "-o", str(out)]) == 0
    assert "condition number of the stacked base regressor" in capsys.readouterr().out
    lines = out.read_text().splitlines()
    assert lines[0] == "t,qr1,qr2,dqr1,dqr2,ddqr1,ddqr2"
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    assert data.shape == (201, 7) and data[-1, 0] == pytest.approx(2.0)


def test_excite_of_explicit_dynamics_is_one_line(tmp_path, capsys):
    assert_input_error(["excite", "egeland3", "-o", str(tmp_path / "t.csv")], capsys, "no parameter regressor",
                       tmp_path / "t.csv")


@pytest.mark.parametrize("extra, message", [
    (["--dt", "1e-7"], "MB of CSV"),
    (["--dt", "1e-300"], "MB of CSV"),
    (["--periods", "100000"], "MB of CSV"),
    (["--harmonics", "100000"], "at most 50"),
    (["--seed", "-1"], "must be >= 0"),
])
def test_options_that_ask_for_too_much_are_one_line(extra, message, tmp_path, capsys):
    """These ended in MemoryError or ValueError tracebacks (issue 23); now refused before
    the optimiser runs, nothing written."""
    out = tmp_path / "traj.csv"
    assert_input_error(["excite", "planar2", "-o", str(out), *extra], capsys, message, out)
