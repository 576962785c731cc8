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
    assert quantities == set(validate.QUANTITIES + validate.DERIVATIVES + validate.KINEMATICS)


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


def _independent_near_singular_count(samples: int, seed: int) -> int:
    """States of validate's draw where the book's planar2 has cond(J M^-1 J^T), unit
    diagonal, above TASK_CONDITION_MAX: J and M by hand (Lewis et al.), not from ctgen."""
    import numpy as np
    import reference_planar2 as book
    from conftest import planar2_closed_form_jacobian

    from ctgen.build.targets import TASK_CONDITION_MAX, task_condition
    from ctgen.common.verification import random_states

    count = 0
    for q, _, _, _ in random_states(2, samples, seed):
        J = planar2_closed_form_jacobian(q, book.A1, book.A2)[:2]  # the task rows x, y
        count += task_condition(J @ np.linalg.solve(book.inertia_matrix(q), J.T)) > TASK_CONDITION_MAX
    return count


def test_validate_says_how_many_near_singular_states_it_set_aside(planar2_spec, planar2_dir):
    """Seed 91 draws q2 = 3.14156 (folded back, cond 1.2e8) as its 5th state: Lambda and
    the task laws are not judged there, and the table says so; the other states are."""
    report = validate.validate(planar2_spec, samples=8, seed=91, generated_dir=planar2_dir)
    assert report.passed, report.table()
    (set_aside,) = report.set_aside
    assert set_aside.quantities == validate.NEAR_SINGULAR_CHECKS == ("Lambda", "ct_task", "osc")
    assert set_aside.count == _independent_near_singular_count(8, 91) == 1
    lines = report.table().splitlines()
    assert lines[-2] == ("Lambda, ct_task, osc: 1 of 8 states set aside as near-singular "
                         "(cond(J_t M^-1 J_t^T), unit diagonal, > 1e+06)")
    assert lines[-1] == "all checks passed"
    assert report.to_dict()["set_aside"] == [{"quantities": ("Lambda", "ct_task", "osc"), "count": 1,
                                              "reason": set_aside.reason}]


def test_validate_verb_prints_the_set_aside_states(capsys):
    from ctgen import commands

    assert commands.main(["validate", "planar2", "--samples", "8", "--seed", "91"]) == 0
    assert "Lambda, ct_task, osc: 1 of 8 states set aside as near-singular" in capsys.readouterr().out


def test_the_task_condition_ignores_units_and_sees_singularities():
    """A mobility whose rows are in m and rad is badly scaled, not singular: its plain
    cond_2 is 1e8, the scaled one 1; a rank-deficient one (a singular pose) is inf."""
    import numpy as np

    from ctgen.build.targets import task_condition

    units = np.diag([1e4, 1e-4])
    assert np.linalg.cond(units) == pytest.approx(1e8) and task_condition(units) == pytest.approx(1.0)
    coupled = np.array([[1.0, 0.5], [0.5, 1.0]])
    D = np.diag([100.0, 0.01])
    assert task_condition(D @ coupled @ D) == pytest.approx(task_condition(coupled)) == pytest.approx(3.0)
    J = np.array([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0]])  # dependent rows
    assert task_condition(J @ J.T) > 1e15
    assert task_condition(np.zeros((2, 2))) == np.inf and task_condition(np.full((2, 2), np.nan)) == np.inf
