"""ctgen derivatives: the four routes agree, and a wrong route would be caught."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
from conftest import ctgen_env

from ctgen import spec
from ctgen.verify import derivatives


def test_all_routes_agree_on_planar2():
    report = derivatives.compare(spec.load("planar2"), samples=5, seed=3)
    assert report.passed, report.table()
    pairs = {(p.quantity, p.reference) for p in report.checks}
    assert ("dMu_dq", "ad-fwd vs ad-rev") in pairs and ("lin_F", "fd vs c") in pairs
    assert len(pairs) == 3 * 10 + 6


def test_central_difference_of_a_known_function():
    # d/dx (sin x0 x1, x1^3) = [[x1 cos(x0 x1), x0 cos(x0 x1)], [0, 3 x1^2]]
    x = np.array([0.3, -1.2])
    J = derivatives.central_difference(lambda v: np.array([np.sin(v[0] * v[1]), v[1] ** 3]), x)
    expected = np.array([[x[1] * np.cos(x[0] * x[1]), x[0] * np.cos(x[0] * x[1])], [0, 3 * x[1] ** 2]])
    np.testing.assert_allclose(J, expected, atol=1e-9)


def test_a_disagreeing_pair_fails():
    from ctgen.common.verification import Check

    result = Check("dN_dq", "sympy vs c", derivatives._tolerance("sympy", "c"))
    result.record(1e-9)
    assert not result.passed
    result = Check("dN_dq", "sympy vs fd", derivatives._tolerance("sympy", "fd"))
    result.record(1e-9)
    assert result.passed


def test_command_on_egeland3(tmp_path):
    done = subprocess.run([sys.executable, "-m", "ctgen", "derivatives", "egeland3", "--samples", "5"], cwd=tmp_path,
                          capture_output=True, text=True, env=ctgen_env())
    assert done.returncode == 0, done.stdout + done.stderr
    assert "all checks passed" in done.stdout and "lin_F    fd vs c" in done.stdout
