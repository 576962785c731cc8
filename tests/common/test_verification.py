"""Common, verification (gen/ctgen/common/verification.py): relative errors, central differences,
residuals and the Check/Report rows every ``ctgen validate``/``derivatives`` table prints."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ctgen.common import verification as v

#: Comparisons of a few flops on O(1) numbers: rounding only, far below 1e-14.
ROUNDING = 1e-14
#: Central differences with FD_STEP = 1e-5 on the O(1) test function: truncation
#: h^2/6 |f'''| ~ 2e-11 and rounding eps |f| / h ~ 3e-11, so 1e-9 leaves a wide margin.
FD_ACCURACY = 1e-9


def test_relative_error_is_relative_to_the_reference():
    # max |v - r| = 0.2 (second entry), max |r| = 4: 0.05.
    assert v.relative_error([1.0, 4.2], [1.0, 4.0]) == pytest.approx(0.05, rel=ROUNDING)
    assert v.relative_error([-3.0], [-2.0]) == pytest.approx(0.5, rel=ROUNDING)
    assert v.relative_error(np.eye(2), np.eye(2)) == 0.0


def test_relative_error_of_near_zero_references_uses_the_floor():
    # |r| = 1e-6 < SCALE_FLOOR: the 1e-6 difference is judged against the floor.
    assert v.relative_error([2e-6], [1e-6]) == pytest.approx(1e-6 / v.SCALE_FLOOR, rel=ROUNDING)
    assert v.relative_error([1e-9], [0.0]) == pytest.approx(1e-9 / v.SCALE_FLOOR, rel=ROUNDING)


def test_relative_error_with_a_larger_scale():
    # Cancellation: terms of size 10 summed to 1; the 0.1 error is judged against 10.
    assert v.relative_error([1.1], [1.0], scale=10.0) == pytest.approx(0.01, rel=ROUNDING)
    # A scale below the reference's size changes nothing.
    assert v.relative_error([1.1], [1.0], scale=0.5) == pytest.approx(0.1, rel=ROUNDING)


def _f(x):
    return np.array([np.sin(x[0]) * x[1], x[1] ** 2])


def _jacobian(x):
    return np.array([[np.cos(x[0]) * x[1], np.sin(x[0])], [0.0, 2 * x[1]]])


@pytest.mark.parametrize("x", [np.array([0.7, -1.3]), np.array([-2.1, 0.4]), np.array([0.0, 0.0])])
def test_central_difference_matches_the_analytic_jacobian(x):
    got = v.central_difference(_f, x)
    assert got.shape == (2, 2)
    np.testing.assert_allclose(got, _jacobian(x), atol=FD_ACCURACY)


def test_central_difference_is_exact_for_quadratics_at_any_step():
    # (f(x + h) - f(x - h)) / 2h is exact for polynomials of degree <= 2, whatever h:
    # d(x1^2)/dx1 and d(sin x0 x1)/dx1 (linear in x1) come out exactly even at h = 0.5.
    x = np.array([0.7, -1.3])
    got = v.central_difference(_f, x, step=0.5)
    assert got[1, 1] == pytest.approx(2 * x[1], abs=ROUNDING)
    assert got[0, 1] == pytest.approx(np.sin(x[0]), abs=ROUNDING)
    # ... while d/dx0 of sin is off by the truncation term, sin(h)/h - 1 ~ -h^2/6.
    expected = np.cos(x[0]) * x[1] * np.sin(0.5) / 0.5
    assert got[0, 0] == pytest.approx(expected, abs=ROUNDING)


def test_central_difference_flattens_matrix_values():
    # f(x) = [[x0, x0 x1], [0, x1^3]] (column-major or not, ravel is row-major): 4 rows.
    x = np.array([1.5, -0.5])
    got = v.central_difference(lambda y: np.array([[y[0], y[0] * y[1]], [0.0, y[1] ** 3]]), x)
    expected = np.array([[1.0, 0.0], [x[1], x[0]], [0.0, 0.0], [0.0, 3 * x[1] ** 2]])
    assert got.shape == (4, 2)
    np.testing.assert_allclose(got, expected, atol=FD_ACCURACY)


def test_derivative_error_is_relative_to_the_function_too():
    # Jacobian entries 1e-4, f of size 2: the 1e-6 difference is judged against 2.
    assert v.derivative_error([[1.01e-4]], [[1e-4]], [2.0]) == pytest.approx(1e-6 / 2.0, rel=1e-9)
    assert v.derivative_error([[3.3]], [[3.0]], [0.1]) == pytest.approx(0.1, rel=1e-9)


def test_check_records_the_worst_error():
    check = v.Check("M", "reference", tolerance=1e-12)
    assert check.passed and check.worst == 0.0
    for error in (1e-14, 3e-13, 2e-15):
        check.record(error)
    assert check.worst == 3e-13 and check.passed
    check.record(1e-10)
    assert check.worst == 1e-10 and not check.passed


def test_check_with_a_non_finite_error_fails_for_good():
    check = v.Check("fd", "reference", tolerance=1e-12)
    check.record(math.nan)
    assert check.worst == math.inf and not check.passed
    check.record(0.0)  # a later good sample does not hide it
    assert not check.passed


def _report():
    good = v.Check("M", "RNEA columns", 1e-12)
    good.record(1e-15)
    bad = v.Check("fd", "residual", 1e-12)
    bad.record(2.5e-9)
    return v.Report("arm", 7, [good, bad])


def test_report_passes_only_when_every_check_does():
    report = _report()
    assert not report.passed
    assert v.Report("arm", 7, report.checks[:1]).passed


def test_report_to_dict_is_json_with_the_worst_values():
    data = json.loads(json.dumps(_report().to_dict(), allow_nan=False))
    assert data["robot"] == "arm" and data["samples"] == 7 and data["passed"] is False
    assert [c["quantity"] for c in data["checks"]] == ["M", "fd"]
    failing = data["checks"][1]
    assert failing == {"quantity": "fd", "reference": "residual", "tolerance": 1e-12, "worst": 2.5e-9,
                       "passed": False}
    assert data["checks"][0]["passed"] is True


def test_report_to_dict_of_a_non_finite_error_is_strict_json():
    check = v.Check("N", "x", 1e-12)
    check.record(math.inf)
    data = json.loads(json.dumps(v.Report("arm", 1, [check]).to_dict(), allow_nan=False))
    assert data["checks"][0]["worst"] is None and data["passed"] is False


def test_report_table_marks_the_failure():
    lines = _report().table().splitlines()
    assert lines[0] == "arm: 7 seeded random states per check"
    assert lines[2].split()[0] == "M" and lines[2].endswith("ok")
    assert lines[3].split()[0] == "fd" and lines[3].endswith("FAIL") and "2.500e-09" in lines[3]
    assert lines[-1] == "SOME CHECKS FAILED"


def test_solve_error_of_an_exact_solution_is_zero():
    M = np.array([[4.0, 1.0], [1.0, 3.0]])
    x = np.array([1.0, -2.0])
    assert v.solve_error(M, x, M @ x) == 0.0  # small integers: M @ x is exact
    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 6))
    A = A @ A.T + 6 * np.eye(6)
    b = rng.normal(size=6)
    assert v.solve_error(A, np.linalg.solve(A, b), b) < 1e3 * np.finfo(float).eps  # backward stable solve


def test_solve_error_of_a_wrong_solution():
    # M = I, x = (1, 0), b = 0: |M x - b| = 1 over |M| |x| + |b| = 1.
    assert v.solve_error(np.eye(2), [1.0, 0.0], [0.0, 0.0]) == pytest.approx(1.0, rel=ROUNDING)


def test_random_states_are_seeded_and_in_range():
    first = list(v.random_states(3, 20, seed=5))
    again = list(v.random_states(3, 20, seed=5))
    other = list(v.random_states(3, 20, seed=6))
    assert len(first) == 20
    assert all(np.array_equal(a, b) for s, t in zip(first, again) for a, b in zip(s, t))
    assert not np.array_equal(first[0][0], other[0][0])
    for bound, index in ((np.pi, 0), (2.0, 1), (5.0, 2), (20.0, 3)):
        values = np.array([s[index] for s in first])
        assert values.shape == (20, 3) and np.abs(values).max() <= bound
