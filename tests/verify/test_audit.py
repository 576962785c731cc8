"""ctgen audit: finds exactly the misprints of Egeland's eqs (45)-(49), and nothing in consistent
models, by the symbolic route and, where sympy's M is too large, by the numeric one."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import sympy as sp
from conftest import ctgen_env, robot_data
from specs import SPATIAL_ARM

from ctgen import spec
from ctgen.verify import audit

J11, J22, J23, J33, M2, M3 = sp.symbols("J11 J22 J23 J33 M2 M3", real=True)
q1, q2, q3 = sp.symbols("q1:4", real=True)
dq1, dq2, dq3 = sp.symbols("dq1:4", real=True)
C2, C23, S3 = sp.cos(q2), sp.cos(q2 + q3), sp.sin(q3)


def _same(a: sp.Expr, b: sp.Expr) -> bool:
    return sp.simplify(sp.expand_trig(sp.expand(a - b))) == 0


@pytest.fixture(scope="module")
def printed():
    return audit.run(spec.load("egeland3"))


def test_printed_egeland3_has_exactly_three_inconsistent_terms(printed):
    assert not printed.consistent
    failures = [(f.check, f.entry) for f in printed.findings if f.failure]
    assert failures == [
        ("M from velocity terms", "M[1,1]"),
        ("velocity terms from M", "n[2] (velocity terms)"),
        ("gravity from a potential", "n[2] (gravity terms)"),
    ]


def test_corrections_are_the_physical_ones_worked_by_hand(printed):
    # hand: the dq1 terms of n1, n2, n3 are -1/2 dJ1/dq2, ... of J1 with 2 J23 C2 C23
    assert _same(printed.corrected_M[0, 0], J11 + J22 * C2**2 + J33 * C23**2 + 2 * J23 * C2 * C23)
    # hand: Christoffel symbols of M22 = J22 + 2 J23 C3 + J33 give -J23 S3 (2 dq2 dq3 + dq3^2) in V2
    dq1_terms = printed.corrected_V[1].coeff(dq1, 2) * dq1**2
    assert _same(printed.corrected_V[1] - dq1_terms, -J23 * S3 * (2 * dq2 * dq3 + dq3**2))
    # hand: P = -M2 S2 - M3 S23 (paper sign n_g = -dP/dq is M2 C2 + M3 C23)
    assert _same(printed.corrected_G[1], -(M2 * C2 + M3 * C23))
    assert _same(printed.corrected_G[2], -M3 * C23)
    # and the findings print the corrected expressions in the paper's sign
    gravity = [f for f in printed.findings if f.check == "gravity from a potential"][0]
    assert _same(sp.sympify(gravity.corrected, locals={"M2": M2, "M3": M3, "q2": q2, "q3": q3}),
                 M2 * C2 + M3 * C23)


@pytest.mark.parametrize("robot", ["egeland3c", "planar2"])
def test_consistent_models_pass(robot):
    report = audit.run(spec.load(robot))
    assert report.consistent, report.text()


NOT_DEFINITE = b'''
name = "wobbly"
[parameters]
a = 1.0
[[joints]]
name = "j1"
[[joints]]
name = "j2"
range = [-1.0, 1.0]
[dynamics]
form = "mass_matrix"
convention = "M qdd + N = tau"
M = [["2 + a", "2*cos(q2)"], ["2*cos(q2)", "1"]]
N = ["0", "0"]
'''


def test_indefinite_inertia_is_found():
    # hand: det = 3 - 4 cos(q2)^2 < 0 for |q2| < 0.52 rad, inside the declared range
    report = audit.run(spec.parse(NOT_DEFINITE, "wobbly.toml"))
    failures = [f.check for f in report.findings if f.failure]
    # N = 0 also contradicts the q2-dependent M12 (its Christoffel terms are missing), which
    # the audit reports as well: zero velocity terms imply a constant M12
    assert failures == ["M positive definite", "M from velocity terms"]


def test_asymmetric_inertia_is_found():
    text = NOT_DEFINITE.replace(b'["2*cos(q2)", "1"]', b'["0", "5"]')
    report = audit.run(spec.parse(text, "lopsided.toml"))
    assert [f.check for f in report.findings if f.failure][0] == "M symmetric"


@pytest.mark.parametrize("robot,status", [("egeland3", 1), ("egeland3c", 0)])
def test_command_exit_status(robot, status, tmp_path):
    done = subprocess.run([sys.executable, "-m", "ctgen", "audit", robot], capture_output=True, text=True,
                          env=ctgen_env(), cwd=tmp_path)
    assert done.returncode == status, done.stderr
    assert ("3 inconsistent term(s)" if status else "model is consistent") in done.stdout


# -- the numeric route (docs/verification.md#routes) --------------------------------------------


def _failures(report) -> list:
    return [(f.check, f.entry) for f in report.findings if f.failure]


def test_small_models_keep_the_symbolic_route(printed):
    assert printed.route == "symbolic" and printed.skipped == ""
    assert "route" not in printed.text()


def test_numeric_route_finds_the_same_misprints_as_the_symbolic_one(printed):
    numeric = audit.numeric_audit(spec.load("egeland3"), "forced for the test")
    assert numeric.checks == printed.checks
    assert _failures(numeric) == [
        ("M from velocity terms", "M[1,1]"),
        ("velocity terms from M", "n[2] (velocity terms)"),
        ("gravity from a potential", "n[2], n[3] (gravity terms)"),
    ]
    assert numeric.corrected_M is None and numeric.route == "numeric"
    lines = numeric.text().splitlines()
    assert lines[1:3] == ["symbolic route skipped: forced for the test", audit.NUMERIC_ROUTE]


@pytest.mark.parametrize("robot", ["egeland3c", "planar2"])
def test_numeric_route_passes_consistent_models(robot):
    report = audit.numeric_audit(spec.load(robot), "forced")
    assert report.consistent, report.text()


def test_numeric_route_finds_an_indefinite_and_an_asymmetric_inertia():
    wobbly = spec.parse(NOT_DEFINITE, "wobbly.toml")
    numeric = audit.numeric_audit(wobbly, "forced")
    assert _failures(numeric) == _failures(audit.run(wobbly)) == [("M positive definite", "M"),
                                                                  ("M from velocity terms", "M[1,2]")]
    assert numeric.findings[0].problem == audit.run(wobbly).findings[0].problem  # the same eigenvalue, same q
    lopsided = spec.parse(NOT_DEFINITE.replace(b'["2*cos(q2)", "1"]', b'["0", "5"]'), "lopsided.toml")
    assert _failures(audit.numeric_audit(lopsided, "forced"))[0] == ("M symmetric", "M[1,2]")


def test_christoffel_terms_of_a_known_gradient():
    # hand: M = [[a + b cos q2, 0], [0, c]] gives V1 = -b sin q2 dq1 dq2, V2 = b/2 sin q2 dq1^2
    b, q2, dq = 0.7, 0.4, np.array([[1.3, -0.6]])
    gradient = np.zeros((1, 2, 2, 2))
    gradient[0, 0, 0, 1] = -b * np.sin(q2)
    expected = [[-b * np.sin(q2) * dq[0, 0] * dq[0, 1], b / 2 * np.sin(q2) * dq[0, 0] ** 2]]
    np.testing.assert_allclose(audit.christoffel_terms(gradient, dq), expected, rtol=1e-14)


def test_the_size_guard_sends_a_large_chain_to_the_numeric_route():
    """The spatial 3-joint arm: M of 16192 operations, friction, armature, a prismatic joint."""
    report = audit.run(spec.parse(SPATIAL_ARM, "spatial3.toml"))
    assert report.route == "numeric" and "above SYMBOLIC_MAX_OPS" in report.skipped
    assert report.consistent, report.text()


@pytest.mark.parametrize("robot", ["stanford", "puma560"])
def test_six_joint_arms_take_the_numeric_route(robot):
    report = audit.run(spec.load(robot))
    assert report.route == "numeric" and report.consistent, report.text()


def test_the_panda_command_takes_the_numeric_route(tmp_path):
    """7 joints: did not finish in 15 minutes before the size guard; now seconds (not asserted)."""
    done = subprocess.run([sys.executable, "-m", "ctgen", "audit", robot_data("panda_description/urdf/panda.urdf"),
                           "--tip", "panda_hand"], capture_output=True, text=True, env=ctgen_env(), cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.splitlines()
    assert lines[1].startswith("symbolic route skipped: M has ") and lines[2] == audit.NUMERIC_ROUTE
    assert lines[-1] == "model is consistent"
