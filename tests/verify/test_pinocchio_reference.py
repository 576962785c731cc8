"""``validate --against pinocchio``: the generated C against Pinocchio's algorithms."""

from __future__ import annotations

from dataclasses import replace

import pytest
import sympy as sp
from conftest import DOUBLE_PENDULUM, PANDA, UR5, robot_data

from ctgen import commands, spec
from ctgen.verify import validate


def _panda():
    return spec.load(robot_data(PANDA), selection=spec.ChainSelection(tip="panda_hand"))


@pytest.mark.parametrize("name, samples", [
    pytest.param("panda", 1000, marks=pytest.mark.slow), pytest.param("ur5", 1000, marks=pytest.mark.slow),
    pytest.param("puma560", 200, marks=pytest.mark.slow), pytest.param("stanford", 200, marks=pytest.mark.slow),
    ("planar2", 200), ("double_pendulum", 200)])
def test_generated_code_agrees_with_pinocchio(name, samples):
    robot = {"panda": _panda, "ur5": lambda: spec.load(robot_data(UR5)),
             "double_pendulum": lambda: spec.load(robot_data(DOUBLE_PENDULUM))}.get(name, lambda: spec.load(name))()
    report = validate.validate_against_pinocchio(robot, samples=samples)
    assert report.passed, report.table()
    # the dynamics, then the tip's kinematics and the task-space laws (ctgen.verify.validate.KINEMATICS)
    assert {c.quantity for c in report.checks} == {"M", "N", "G", "id", "fd", "ct_pd", "dN_dq", "dN_ddq",
                                                   "id_derivatives", "fd_derivatives", "step", *validate.KINEMATICS}


def test_a_wrong_mass_is_caught():
    """Pinocchio reads the URDF file itself: code generated for a link 10 % heavier than the
    file says must fail against it (a 2-joint arm is enough to show it, and quick)."""
    robot = spec.load(robot_data(DOUBLE_PENDULUM))
    joints = list(robot.joints)
    joints[1] = replace(joints[1], mass=joints[1].mass * sp.Rational(11, 10))
    wrong = replace(robot, joints=tuple(joints), digest="tampered")
    report = validate.validate_against_pinocchio(wrong, samples=5)
    assert not report.passed
    assert {"M", "G", "id"} <= {c.quantity for c in report.checks if not c.passed}
    assert validate.validate_against_pinocchio(robot, samples=5).passed  # the file's own mass agrees


@pytest.mark.slow
def test_locked_joint_matches_pinocchio_reduced_model():
    robot = spec.load(robot_data(UR5), selection=spec.ChainSelection(locks={"elbow_joint": 0.3}))
    report = validate.validate_against_pinocchio(robot, samples=100, locks={"elbow_joint": 0.3})
    assert report.passed, report.table()


@pytest.mark.slow
def test_validate_against_pinocchio_verb(capsys):
    assert commands.main(["validate", robot_data(UR5), "--against", "pinocchio", "--samples", "20"]) == 0
    out = capsys.readouterr().out
    assert "Pinocchio crba" in out and "all checks passed" in out
