"""The default posture of a task-space run (ctgen.run.posture, simulate.default_posture):
Yoshikawa's manipulability against planar2's closed form, the search's optimum against the
closed form and, on the UR5 and the Panda, against Pinocchio's Jacobian (a stationary
point and a local maximum of w found by finite differences); and the default runs that
used to diverge in the straight-arm singularity.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import arm_spec

from ctgen import commands
from ctgen.analysis import pinocchio_reference
from ctgen.run import posture, simulate

#: The search's optimum is L-BFGS-B's, on a finite-difference gradient (steps of 1e-8):
#: w is flat at its maximum, so the angle is good to about the square root of its
#: tolerances (1e-5 rad here).
OPTIMUM_ANGLE = 1e-4
#: Finite-difference step of the checks below (rad): large enough that a second
#: difference of log w (of size 1) stands well above the rounding of J (1e-16 / h^2).
STEP = 1e-3
#: The first difference of log w at the optimum: L-BFGS-B's projected gradient tolerance
#: (1e-5) plus the central difference's own error, h^2 times the third derivative (~1).
STATIONARY = 1e-4
#: The tip follows the default line to the error of the book timing's quintic, a few 1e-8
#: m (the figures of docs/kinematics.md); a run at the singularity diverges or errs by cm.
TRACKING = 1e-6


def planar2_jacobian(q, a1=1.0, a2=1.0):
    """The tip's geometric J of the planar elbow arm (Lewis et al., Example 2.2-2), by hand."""
    s1, c1, s12, c12 = math.sin(q[0]), math.cos(q[0]), math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
    J = np.zeros((6, 2))
    J[0] = [-a1 * s1 - a2 * s12, -a2 * s12]
    J[1] = [a1 * c1 + a2 * c12, a2 * c12]
    J[5] = [1.0, 1.0]
    return J


def test_log_manipulability_is_the_closed_form_of_planar2():
    """det J_v = a1 a2 sin q2 for the planar elbow arm (x, y rows)."""
    for q2 in (0.3, 1.0, 2.5, -0.7):
        J = planar2_jacobian([0.4, q2], a1=1.5, a2=0.8)
        assert posture.log_manipulability(J, 2) == pytest.approx(math.log(1.5 * 0.8 * abs(math.sin(q2))), abs=1e-14)
    assert posture.log_manipulability(planar2_jacobian([0.4, 0.0]), 2) < -30  # straight: rounding only
    assert posture.log_manipulability(planar2_jacobian([0.4, 0.0]), 2, 1e-9) == pytest.approx(
        math.log(math.sqrt(5.0) + 1e-9) + math.log(1e-9), abs=1e-6)  # the floor: |J_v| = sqrt(5) along the arm


def test_position_rank():
    assert posture.position_rank(2, 2) == 2  # planar2: x, y
    assert posture.position_rank(3, 3) == 3
    assert posture.position_rank(2, 3) == 2  # two joints cannot span three directions
    assert posture.position_rank(6, 6) == 3 and posture.position_rank(7, 6) == 3


def test_search_bounds():
    """A range shrunk about its middle; a full turn about the start; a slide held."""
    bounds = posture.search_bounds([-1.0, None, None], [3.0, None, None], [True, True, False], [0.5, 0.5, 0.2])
    assert bounds == [(1.0 - 1.8, 1.0 + 1.8), (0.5 - math.pi, 0.5 + math.pi), (0.2, 0.2)]


FREE = [(-math.pi, math.pi)] * 2


def test_the_search_finds_the_right_angled_elbow():
    """From planar2's old default (0.5, 0.5): q2 = pi/2, and q1, which w does not depend
    on, unchanged; from the straight arm, a right angle too."""
    found = posture.most_manipulable_posture(planar2_jacobian, [0.5, 0.5], FREE, 2)
    assert abs(found[0] - 0.5) < OPTIMUM_ANGLE and abs(found[1] - math.pi / 2) < OPTIMUM_ANGLE
    found = posture.most_manipulable_posture(planar2_jacobian, [0.5, 0.0], FREE, 2)
    assert abs(abs(found[1]) - math.pi / 2) < OPTIMUM_ANGLE


def test_the_search_keeps_to_its_bounds():
    """With q2 held to [0, 1], w = sin q2 is largest at the bound; a slide held by
    search_bounds stays where it is."""
    found = posture.most_manipulable_posture(planar2_jacobian, [0.5, 0.5], [FREE[0], (0.0, 1.0)], 2)
    assert found[1] == pytest.approx(1.0, abs=1e-12)
    found = posture.most_manipulable_posture(planar2_jacobian, [0.5, 0.5], [FREE[0], (0.5, 0.5)], 2)
    assert found[1] == 0.5


def _pinocchio_log_w(reference, frame: str, q, rank: int) -> float:
    _, _, J, _ = reference.frame(frame, np.asarray(q, dtype=float), np.zeros(len(q)))
    return posture.log_manipulability(J, rank)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_default_posture_is_a_maximum_of_pinocchios_manipulability(name):
    """The default posture, found with ctgen's compiled J, is a stationary point and a
    local maximum of w computed from Pinocchio's frame Jacobian (central differences of
    log w along every joint away from a bound), and w there exceeds w at the start."""
    robot = arm_spec(name)
    code = simulate.run_code(robot, simulate.SimulationOptions())
    found = np.array(simulate.default_posture(robot, code))
    reference = pinocchio_reference.reference_for(robot)
    start = simulate.search_start(robot)
    bounds = posture.search_bounds([j.lower for j in robot.joints], [j.upper for j in robot.joints],
                                   [j.type == "revolute" for j in robot.joints], start)

    def log_w(q):
        return _pinocchio_log_w(reference, robot.tip_frame, q, 3)

    centre = log_w(found)
    assert centre > log_w(start) + 0.1
    for i, (low, high) in enumerate(bounds):
        if (low is not None and found[i] - STEP < low) or (high is not None and found[i] + STEP > high):
            continue  # held by a bound: no stationarity to check
        step = np.zeros(robot.nq)
        step[i] = STEP
        up, down = log_w(found + step), log_w(found - step)
        assert abs(up - down) / (2 * STEP) < STATIONARY, (i, up, down)
        assert up + down - 2 * centre < 1e-9, (i, up, down, centre)  # not a minimum along any joint


def test_planar2_follows_the_default_line(capsys):
    """`ctgen simulate planar2 --controller ct_task --task-trajectory line` with every
    default: once the posture was (0.5, 0.5), 1.94 m out of a 2 m reach, and the line of
    0.1 m along x left the reach, so the run diverged at t = 0.70 s."""
    assert commands.main(["simulate", "planar2", "--controller", "ct_task", "--task-trajectory", "line",
                          "--duration", "2"]) == 0
    out = capsys.readouterr().out
    assert "posture q-rest = [0.5, 1.571] rad" in out
    position = float(out.split("position ")[1].split(" m")[0])
    assert position < TRACKING


@pytest.mark.slow
@pytest.mark.parametrize("trajectory", ["line", "circle", "pose"])
def test_ur5_follows_the_default_references(trajectory):
    """The UR5 from the default posture, exact inverse (damping 0): once its elbow went
    straight within half a second on each of these and the run diverged."""
    robot = arm_spec("ur5")
    options = simulate.SimulationOptions(controller="osc", task_trajectory=trajectory, duration=2.0, log_every=10)
    result = simulate.simulate_spec(robot, options)
    after = result.t >= 1.0
    ex = np.abs(result.block("ex"))
    reference_error = 1e-4 if trajectory == "circle" else TRACKING  # the book timing's lag on a circle
    assert ex[after, :3].max() < reference_error and ex[after, 3:].max() < reference_error
