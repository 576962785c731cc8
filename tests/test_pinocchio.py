"""``validate --against pinocchio``: the generated C against Pinocchio's algorithms."""

from __future__ import annotations

from dataclasses import replace

import pytest
import sympy as sp
from conftest import PANDA, UR5, robot_data
from ctgen import commands, spec
from ctgen.analysis import validate


def _panda():
    return spec.load(robot_data(PANDA), selection=spec.ChainSelection(tip="panda_hand"))


@pytest.mark.parametrize("name, samples", [("panda", 1000), ("ur5", 1000), ("puma560", 200), ("stanford", 200),
                                           ("planar2", 200)])
def test_generated_code_agrees_with_pinocchio(name, samples):
    robot = {"panda": _panda, "ur5": lambda: spec.load(robot_data(UR5))}.get(name, lambda: spec.load(name))()
    report = validate.validate_against_pinocchio(robot, samples=samples)
    assert report.passed, report.table()
    assert {c.quantity for c in report.checks} == {"M", "N", "G", "id", "fd", "ct_pd", "dN_dq", "dN_ddq"}


def test_a_wrong_mass_is_caught():
    """The URDF file says link 3 weighs 3.2286 kg; code generated for 3.5 kg must fail."""
    robot = _panda()
    joints = list(robot.joints)
    joints[2] = replace(joints[2], mass=sp.Float(3.5))
    wrong = replace(robot, joints=tuple(joints), digest="tampered")
    report = validate.validate_against_pinocchio(wrong, samples=5)
    assert not report.passed
    assert {"M", "G", "id"} <= {c.quantity for c in report.checks if not c.passed}


def test_locked_joint_matches_pinocchio_reduced_model():
    robot = spec.load(robot_data(UR5), selection=spec.ChainSelection(locks={"elbow_joint": 0.3}))
    report = validate.validate_against_pinocchio(robot, samples=100, locks={"elbow_joint": 0.3})
    assert report.passed, report.table()


def test_validate_against_pinocchio_verb(capsys):
    assert commands.main(["validate", robot_data(UR5), "--against", "pinocchio", "--samples", "20"]) == 0
    out = capsys.readouterr().out
    assert "Pinocchio crba" in out and "all checks passed" in out
