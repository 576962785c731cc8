"""The default posture of a task-space run (ctgen.simulate.posture, closed_loop.default_posture):
Yoshikawa's manipulability against planar2's closed form, the search's optimum against the
closed form and, on the UR5 and the Panda, against Pinocchio's Jacobian (a stationary
point and a local maximum of w found by finite differences); and the default runs that
used to diverge in the straight-arm singularity.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import arm_spec, assert_input_error, planar2_closed_form_jacobian
from specs import PLANAR3

from ctgen import commands, spec
from ctgen.simulate import closed_loop, posture
from ctgen.simulate.options import SimulationOptions, from_fields
from ctgen.verify import pinocchio_reference

#: The search's optimum is L-BFGS-B's, on a finite-difference gradient (steps of 1e-8):
#: w is flat at its maximum, so the angle is good to about the square root of its
#: tolerances (1e-5 rad here).
OPTIMUM_ANGLE = 1e-4
#: Finite-difference step of the checks below (rad): large enough that a second
#: difference of log w (of size 1) stands well above the rounding of J (1e-16 / h^2).
STEP = 1e-3
#: The slope of log w at the default posture: it is rounded to 1e-4 (posture.DECIMALS), so
#: up to the curvature (a few 1/rad^2) times 5e-5, plus L-BFGS-B's projected gradient
#: tolerance (1e-5) and the central difference's own error, h^2 times the third derivative.
STATIONARY = 1e-3
#: Curvature of log w (1/rad^2) the Hessian's largest eigenvalue may show at a maximum:
#: its second differences carry h^2 times the fourth derivative (~10) and rounding of
#: 1e-16 / h^2.
CURVATURE = 1e-3
#: How far a joint w does not depend on may move in a search from a singular start (rad):
#: the rounding of the zero singular value, bounded by posture.SINGULAR_FLOOR.
SINGULAR_START = 1e-3
#: The tip follows the default line to the error of the book timing's quintic, a few 1e-8
#: m (the figures of docs/kinematics.md); a run at the singularity diverges or errs by cm.
TRACKING = 1e-6


def planar2_jacobian(q, a1=1.0, a2=1.0):
    """planar2's J by hand, planar2's own link lengths by default."""
    return planar2_closed_form_jacobian(q, a1, a2)


def test_log_manipulability_is_the_closed_form_of_planar2():
    """det J_v = a1 a2 sin q2 for the planar elbow arm (x, y rows)."""
    for q2 in (0.3, 1.0, 2.5, -0.7):
        J = planar2_jacobian([0.4, q2], a1=1.5, a2=0.8)
        assert posture.log_manipulability(J[:3], 2) == pytest.approx(math.log(1.5 * 0.8 * abs(math.sin(q2))), abs=1e-14)
    straight = planar2_jacobian([0.4, 0.0])
    assert posture.log_manipulability(straight[:3], 2) < -30  # rounding only
    assert posture.log_manipulability(straight[:3], 2, 1e-9) == pytest.approx(
        math.log(math.sqrt(5.0) + 1e-9) + math.log(1e-9), abs=1e-6)  # the floor; |J_v| = sqrt(5) along the arm


def test_the_measure_is_the_position_squared_times_the_determinant():
    """log w_p^2 w_t: w_p from the position rows' Gram determinant, w_t = |det J| for a
    square J; a task without the rotation rows counts w_p alone (squared)."""
    rng = np.random.default_rng(3)
    J = rng.normal(size=(6, 6))
    w_p = math.sqrt(np.linalg.det(J[:3] @ J[:3].T))
    assert posture.log_posture_measure(J, 6) == pytest.approx(2 * math.log(w_p) + math.log(abs(np.linalg.det(J))),
                                                              abs=1e-12)
    scaled = J.copy()
    scaled[3:] *= 0.2  # the rotation rows' unit: w_t scales, its maximiser does not move
    assert posture.log_posture_measure(scaled, 6) - posture.log_posture_measure(J, 6) == pytest.approx(
        3 * math.log(0.2), abs=1e-12)
    assert posture.log_posture_measure(planar2_jacobian([0.4, 1.0]), 2) == pytest.approx(2 * math.log(math.sin(1.0)),
                                                                                         abs=1e-14)


def _joint(lower, upper, kind="revolute"):
    """What search_start and search_bounds read of a JointSpec."""
    return SimpleNamespace(lower=lower, upper=upper, type=kind)


def test_search_start():
    """START_ANGLE inside a range; a range's midpoint; START_ANGLE in from a lone limit."""
    joints = [_joint(None, None), _joint(-1.0, 3.0), _joint(-3.0, -1.0), _joint(None, 0.2), _joint(2.0, None)]
    assert posture.search_start(joints) == [0.5, 0.5, -2.0, 0.2 - 0.5, 2.0 + 0.5]


def test_search_bounds():
    """A range shrunk about its middle and cut to a quarter turn about the start; a lone
    limit kept at a distance; a slide without a range held; a slide's range shrunk; a
    start outside the range, moved into it before the quarter turn is taken."""
    joints = [_joint(-1.0, 3.0), _joint(None, None), _joint(None, 0.2), _joint(None, None, "prismatic"),
              _joint(0.0, 0.4, "prismatic"), _joint(0.3, 100.0)]
    start = [0.5, 0.5, -0.3, 0.2, 0.2, 0.5]
    quarter = math.pi / 2
    margin = 0.05 * math.pi  # 5 % of a range as wide as the window
    inside = 50.15 - 0.45 * 99.7  # the start 0.5, moved into the range shrunk to 90 %
    expected = [(-0.8, 0.5 + quarter), (0.5 - quarter, 0.5 + quarter), (-0.3 - quarter, 0.2 - margin), (0.2, 0.2),
                (0.02, 0.38), (inside, inside + quarter)]
    got = posture.search_bounds(joints, start)
    assert np.array(got) == pytest.approx(np.array(expected), abs=1e-12)


FREE = [(-math.pi, math.pi)] * 2


def test_the_search_finds_the_right_angled_elbow():
    """From planar2's old default (0.5, 0.5): q2 = pi/2, and q1, which w does not depend
    on, unchanged; from the straight arm (and from rounding off it), a right angle too,
    with q1 not thrown about by the rounding of the zero singular value."""
    found = posture.most_manipulable_posture(planar2_jacobian, [0.5, 0.5], FREE, 2)
    assert abs(found[0] - 0.5) < OPTIMUM_ANGLE and abs(found[1] - math.pi / 2) < OPTIMUM_ANGLE
    for straight in (0.0, 1e-12):
        found = posture.most_manipulable_posture(planar2_jacobian, [0.5, straight], FREE, 2)
        assert abs(abs(found[1]) - math.pi / 2) < OPTIMUM_ANGLE and abs(found[0] - 0.5) < SINGULAR_START, found


def test_the_search_keeps_to_its_bounds():
    """With q2 held to [0, 1], w = sin q2 is largest at the bound; a start outside the
    bounds (q2 = 0.5 against [1, 1.2]) is moved in, and w is largest at 1.2."""
    found = posture.most_manipulable_posture(planar2_jacobian, [0.5, 0.5], [FREE[0], (0.0, 1.0)], 2)
    assert found[1] == pytest.approx(1.0, abs=1e-12)
    found = posture.most_manipulable_posture(planar2_jacobian, [0.5, 0.5], [FREE[0], (1.0, 1.2)], 2)
    assert found[1] == pytest.approx(1.2, abs=1e-12)


ARMS = ["planar2", "puma560", "stanford", "ur5", "panda"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["puma560", "ur5", "panda"])
def test_default_posture_is_a_maximum_of_the_measure_by_pinocchio(name):
    """The default posture, found with ctgen's compiled J, is a stationary point and a local
    maximum of the measure computed from Pinocchio's frame Jacobian: central differences
    along every joint a bound does not hold, and the Hessian over those joints (second
    differences) has no positive eigenvalue; and the measure there exceeds the start's."""
    robot = arm_spec(name)
    code = closed_loop.run_code(robot, SimulationOptions())
    found = np.array(closed_loop.default_posture(robot, code))
    reference = pinocchio_reference.reference_for(robot)
    start = posture.search_start(robot.joints)
    bounds = posture.search_bounds(robot.joints, start)

    def measure(q):  # the measure as the search defines it, floor included, of Pinocchio's J
        _, _, J, _ = reference.frame(robot.tip_frame, np.asarray(q, dtype=float), np.zeros(robot.nq))
        return posture.log_posture_measure(J, 6, posture.SINGULAR_FLOOR)

    assert measure(found) > measure(start) + 0.1
    free = [i for i, (low, high) in enumerate(bounds) if low + 2 * STEP < found[i] < high - 2 * STEP]
    assert len(free) >= 3, bounds
    steps = np.eye(robot.nq) * STEP
    for i in free:
        slope = (measure(found + steps[i]) - measure(found - steps[i])) / (2 * STEP)
        assert abs(slope) < STATIONARY, (i, slope)
    hessian = np.array([[(measure(found + steps[i] + steps[j]) - measure(found + steps[i] - steps[j])
                          - measure(found - steps[i] + steps[j]) + measure(found - steps[i] - steps[j]))
                         / (4 * STEP * STEP) for j in free] for i in free])
    assert np.linalg.eigvalsh(0.5 * (hessian + hessian.T)).max() < CURVATURE, hessian


def _posture_printed(out: str) -> list[float]:
    return [float(v) for v in out.split("posture --q-rest ")[1].split()[0].split(",")]


def test_planar2_follows_the_default_line(capsys):
    """`ctgen simulate planar2 --controller ct_task --task-trajectory line` with every
    default: once the posture was (0.5, 0.5), 1.94 m out of a 2 m reach, and the line of
    0.1 m along x left the reach, so the run diverged at t = 0.70 s. Now the elbow is at a
    right angle, the closed form's maximum of w."""
    assert commands.main(["simulate", "planar2", "--controller", "ct_task", "--task-trajectory", "line",
                          "--duration", "2"]) == 0
    out = capsys.readouterr().out
    assert np.abs(np.array(_posture_printed(out)) - [0.5, math.pi / 2]).max() < OPTIMUM_ANGLE
    position = float(out.split("position ")[1].split(" m")[0])
    assert position < TRACKING


def test_the_controllers_numbers_give_the_posture(tmp_path):
    """With --ctrl-param the compiled J takes the parameters (J(q, p)), and the posture is
    the controller's: the same as for an arm whose numbers are the controller's, not the
    plant's own (a planar arm of three links, whose best posture depends on a1)."""
    path = tmp_path / "planar3.toml"
    path.write_text(PLANAR3)
    plant = spec.load(str(path))
    options = from_fields({"law.controller": "osc", "reference.task": "circle", "model.params": {"a1": 0.4}})
    ours = closed_loop.default_posture(plant, closed_loop.run_code(plant, options))
    path.write_text(PLANAR3.replace("a1 = 1.0", "a1 = 0.4"))
    controller = spec.load(str(path))
    theirs = closed_loop.default_posture(controller, closed_loop.run_code(controller, SimulationOptions()))
    own = closed_loop.default_posture(plant, closed_loop.run_code(plant, SimulationOptions()))
    assert ours == theirs and np.abs(np.subtract(ours, own)).max() > 0.05, (ours, theirs, own)


#: A prismatic slide along x with a tool 0.1 m out: one joint, J a single column.
SLIDE = """<robot name="slide">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="prismatic"><parent link="base"/><child link="l1"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="1"/></joint>
  <joint name="t" type="fixed"><parent link="l1"/><child link="tip"/><origin xyz="0.1 0 0"/></joint>
</robot>
"""


def test_a_one_joint_arm_follows_the_default_line(tmp_path, capsys):
    """A one-joint arm (the compiled J's one column comes back flat): the slide along x
    tracks the default line along x."""
    path = tmp_path / "slide.urdf"
    path.write_text(SLIDE)
    assert commands.main(["simulate", str(path), "--controller", "ct_task", "--task-trajectory", "line",
                          "--duration", "2"]) == 0
    out = capsys.readouterr().out
    assert _posture_printed(out) == [0.5]  # w is the same everywhere: the start
    assert float(out.split("position ")[1].split(" m")[0]) < TRACKING


def test_an_explicit_model_has_no_task_space(tmp_path, capsys):
    out = tmp_path / "o.csv"
    assert_input_error(["simulate", "egeland3", "--controller", "osc", "--task-trajectory", "circle",
                        "--csv", str(out)], capsys, "explicit dynamics", out)


@pytest.mark.slow
@pytest.mark.parametrize("law", ["ct_task", "osc"])
@pytest.mark.parametrize("trajectory", ["line", "circle", "pose"])
@pytest.mark.parametrize("name", ARMS)
def test_every_arm_follows_the_default_references(name, trajectory, law):
    """Every arm from its default posture, exact inverse (damping 0), tracks each default
    reference. From 0.5 rad per joint planar2 and the UR5 diverged on the line and the
    circle (straight elbow); with the position's w alone the Stanford arm's wrist was
    singular, and with w_p w_t the Panda's pose run diverged (ctgen.simulate.posture)."""
    robot = arm_spec(name)
    options = from_fields({"law.controller": law, "reference.task": trajectory, "timing.duration": 1.5, "logging.every": 10})
    result = closed_loop.simulate_spec(robot, options)
    after = result.t >= 1.0
    ex = np.abs(result.block("ex"))
    rows = [0, 1] if name == "planar2" else list(range(6))  # planar2 controls x and y
    reference_error = 1e-4 if trajectory == "circle" else TRACKING  # the book timing's lag on a circle
    assert ex[after][:, rows].max() < reference_error
