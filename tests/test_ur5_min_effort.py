"""docs/examples/ur5_min_effort.py: a minimum-effort motion of the UR5 optimised in CasADi on
``robot.casadi()["step"]`` (IPOPT) reaches its goal when its torques are played open loop in
the C runtime (runtime_c/replay.c: ctgen_rk4_step_mech of the generated ur5_fd)."""

from __future__ import annotations

import importlib.util
import sys

import numpy as np
import pytest
from conftest import REPO

EXAMPLE = REPO / "docs" / "examples" / "ur5_min_effort.py"
#: IPOPT's bounds are met to its constraint tolerance, far below this (rad/s, N m).
BOUND_SLACK = 1e-6


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location("ur5_min_effort", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop(spec.name, None)


@pytest.fixture(scope="module")
def result(example):
    return example.run(intervals=50, duration=1.0)


def test_the_optimum_is_found_and_respects_the_urdf_limits(result):
    s, limits = result.solution, result.limits
    assert s.success, s.status
    assert s.tau.shape == (50, 6) and s.q.shape == s.dq.shape == (51, 6) and s.h == pytest.approx(0.02)
    assert np.all(np.abs(s.tau) <= limits.effort + BOUND_SLACK)
    assert np.all(np.abs(s.dq) <= limits.velocity + BOUND_SLACK)
    assert np.all((s.q >= limits.lower - BOUND_SLACK) & (s.q <= limits.upper + BOUND_SLACK))
    assert list(limits.effort) == [150, 150, 150, 28, 28, 28]  # example-robot-data's UR5
    assert 0 < s.cost < result.hold_cost  # moving beats holding the start against gravity


def test_the_torques_played_open_loop_in_c_reach_the_goal(example, result):
    assert result.goal_error < example.GOAL_TOLERANCE
    assert np.abs(result.dq_end).max() < example.GOAL_TOLERANCE  # and at rest
    lines = example.report(result, 50, 1.0)
    assert lines[2].startswith("IPOPT: Solve_Succeeded after ")
    assert lines[-1].endswith("within 0.001 rad of the goal")


def test_the_replay_is_the_c_runtime_and_not_the_optimisers_model(example, result):
    """A wrong torque ends elsewhere: the replay integrates the torques it is given."""
    library = example.replay_library(example.ctgen.load(str(example.ur5_urdf())))
    q, _ = example.replay(library, example.HOME, result.solution.tau * 1.01, result.solution.h)
    assert np.abs(q - result.q1).max() > 10 * example.GOAL_TOLERANCE
