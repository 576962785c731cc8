"""``ctgen validate``: passes on correct code and fails on code generated from another arm."""

from __future__ import annotations

import pytest
from specs import planar2_with

from ctgen import spec
from ctgen.codegen import pipeline
from ctgen.common.verification import central_difference
from ctgen.verify import validate


def test_planar2_validates(planar2_spec, planar2_dir):
    report = validate.validate(planar2_spec, samples=100, generated_dir=planar2_dir)
    assert report.passed, report.table()
    quantities = {c.quantity for c in report.checks}
    assert quantities == set(validate.QUANTITIES + validate.KINEMATICS)


@pytest.mark.slow
def test_builtin_dh_arms_validate():
    for name in ("puma560", "stanford"):
        report = validate.validate(spec.load(name), samples=50)
        assert report.passed, report.table()


def test_validation_catches_a_wrong_model(tmp_path, planar2_spec):
    """C generated for m2 = 1.1 kg, checked against the references for m2 = 1 kg, must fail."""
    heavier = spec.parse(planar2_with("m2 = 1.0 ", "m2 = 1.1 ").encode(), "heavier.toml")
    assert dict(heavier.parameters)["m2"] == 1.1
    pipeline.generate(heavier).write(tmp_path)
    report = validate.validate(planar2_spec, samples=5, generated_dir=tmp_path)
    assert not report.passed
    failed = {c.quantity for c in report.checks if not c.passed}
    assert {"M", "N", "G", "id", "ct_pd"} <= failed
    assert "SOME CHECKS FAILED" in report.table()


def test_central_difference_of_a_closed_form():
    import numpy as np

    f = lambda x: np.array([np.sin(x[0]) * x[1], x[1] ** 3])  # noqa: E731
    x = np.array([0.4, 1.3])
    J = central_difference(f, x)
    exact = np.array([[np.cos(0.4) * 1.3, np.sin(0.4)], [0.0, 3 * 1.3**2]])
    assert np.max(np.abs(J - exact)) < 1e-9


def test_validate_against_mujoco_verb(capsys):
    pytest.importorskip("mujoco")
    from ctgen import commands

    assert commands.main(["validate", "planar2", "--against", "mujoco", "--samples", "20"]) == 0
    out = capsys.readouterr().out
    assert "MuJoCo mj_fullM" in out and "MuJoCo mj_inverse" in out and "all checks passed" in out


def test_mujoco_reads_the_urdf_itself_and_catches_a_wrong_reading():
    """A spec whose link 2 is 10 % heavier than its URDF says (as a misreading would give)
    fails against MuJoCo, which reads the file with its own parser."""
    from dataclasses import replace

    import sympy as sp
    from conftest import DOUBLE_PENDULUM, robot_data

    pytest.importorskip("mujoco")
    robot = spec.load(robot_data(DOUBLE_PENDULUM))
    joints = list(robot.joints)
    joints[1] = replace(joints[1], mass=joints[1].mass * sp.Rational(11, 10))
    # the digest stays (MuJoCo's copy is checked against it); the name keeps its cache entry apart
    report = validate.validate_against_mujoco(replace(robot, name="tampered", joints=tuple(joints)), samples=5)
    assert {"M", "G", "id"} <= {c.quantity for c in report.checks if not c.passed}
    assert validate.validate_against_mujoco(robot, samples=5).passed
