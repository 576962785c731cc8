"""ctgen derivatives: the routes agree, a wrong route would be caught, and sympy's route is
taken only where sympy's M is small (docs/verification.md#routes)."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from conftest import ctgen_env, robot_data
from specs import SPATIAL_ARM

from ctgen import spec
from ctgen.common.errors import SpecError
from ctgen.common.verification import EXACT_TOLERANCE, relative_error
from ctgen.verify import derivatives, pinocchio_reference
from ctgen.verify.validate import PINOCCHIO_TOLERANCE

#: The numeric routes of an arm past the limit, with Pinocchio installed: every pair of
#: them for the three Jacobians, F by casadi, fd, c and pinocchio, id's and fd's
#: derivatives by ad-fwd, ad-rev, fd, c and pinocchio, and the step's Jacobian without
#: pinocchio.
NUMERIC_ROUTES = ["ad-fwd", "ad-rev", "fd", "casadi", "c", "pinocchio"]
NUMERIC_PAIRS = 3 * 10 + 6 + 2 * 10 + 6


def test_all_routes_agree_on_planar2():
    report = derivatives.compare(spec.load("planar2"), samples=5, seed=3)
    assert report.passed, report.table()
    pairs = {(p.quantity, p.reference) for p in report.checks}
    assert ("dMu_dq", "ad-fwd vs ad-rev") in pairs and ("lin_F", "fd vs c") in pairs
    assert ("fd_derivatives", "sympy vs c") in pairs and ("step_jacobian", "fd vs c") in pairs
    assert len(pairs) == 3 * 10 + 6 + 2 * 10 + 6
    # a small arm keeps the symbolic route, and no line about routes
    assert [(r.name, r.ran) for r in report.routes] == [("sympy", True), ("ad-fwd", True), ("ad-rev", True),
                                                         ("fd", True), ("casadi", True), ("c", True)]
    assert "at most SYMBOLIC_MAX_OPS" in report.routes[0].reason
    assert "route" not in report.table()


@pytest.mark.parametrize("robot", ["stanford", "puma560"])
def test_the_size_guard_skips_sympy_on_six_joints(robot):
    dyn, reason = derivatives.symbolic_dynamics(spec.load(robot))
    assert dyn is None
    assert reason.startswith("M has ") and f"above SYMBOLIC_MAX_OPS = {derivatives.SYMBOLIC_MAX_OPS}" in reason
    assert int(reason.split()[2].rstrip("+")) > derivatives.SYMBOLIC_MAX_OPS


def test_the_size_guard_skips_sympy_on_the_panda():
    panda = spec.load(robot_data("panda_description/urdf/panda.urdf"), selection=spec.ChainSelection(tip="panda_hand"))
    dyn, reason = derivatives.symbolic_dynamics(panda)
    assert dyn is None and "above SYMBOLIC_MAX_OPS" in reason


@pytest.fixture(scope="module")
def spatial3():
    """3 joints with tilted axes, a prismatic one, inertias, friction, armature and a
    parameter: M of 16192 operations in sympy, past the limit, and quick to compile."""
    return spec.parse(SPATIAL_ARM, "spatial3.toml")


def test_numeric_routes_agree_past_the_limit(spatial3):
    pytest.importorskip("pinocchio")
    report = derivatives.compare(spatial3, samples=4, seed=2)
    assert report.passed, report.table()
    assert [r.name for r in report.routes if r.ran] == NUMERIC_ROUTES
    assert [r.name for r in report.routes if not r.ran] == ["sympy"]
    assert len(report.checks) == NUMERIC_PAIRS
    # Pinocchio, the independent route, agrees with AD to rounding, viscous friction included
    worst = {(c.quantity, c.reference): c.worst for c in report.checks}
    assert worst[("dN_ddq", "ad-fwd vs pinocchio")] < 1e-12
    lines = report.table().splitlines()
    assert lines[1].startswith("sympy route skipped: M has ") and "docs/verification.md#routes" in lines[1]
    assert lines[2] == "routes: " + ", ".join(NUMERIC_ROUTES)
    data = report.to_dict()
    assert data["routes"][0] == {"name": "sympy", "ran": False, "reason": report.routes[0].reason}


def test_without_pinocchio_its_route_is_skipped_with_the_reason(spatial3, monkeypatch):
    def missing():
        raise SpecError("pinocchio", "", "needs the Pinocchio wheel: pip install pin")

    monkeypatch.setattr(pinocchio_reference, "_pin", missing)
    report = derivatives.compare(spatial3, samples=1)
    assert report.passed, report.table()
    assert "pinocchio route skipped: needs the Pinocchio wheel: pip install pin" in report.table().splitlines()
    assert not any("pinocchio" in c.reference for c in report.checks)


def test_a_wrong_pinocchio_model_is_caught(spatial3):
    """The Pinocchio route is independent of the lowered model: given another arm's (the
    same arm with the prismatic link 10% heavier) it disagrees with every other route."""
    pytest.importorskip("pinocchio")
    heavier = spec.parse(SPATIAL_ARM.replace(b"mass = 0.8", b"mass = 0.88"), "spatial3.toml")
    routes = derivatives.Routes(spatial3)
    routes.pinocchio, _ = derivatives.pinocchio_jacobians(heavier)
    rng = np.random.default_rng(5)
    q, dq = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    values = routes.jacobians("dN_dq", q, dq)
    assert relative_error(values["pinocchio"], values["ad-fwd"]) > 1e3 * PINOCCHIO_TOLERANCE
    assert relative_error(values["c"], values["ad-fwd"]) < EXACT_TOLERANCE
    for name in ("id_derivatives", "fd_derivatives"):
        values = routes.dynamics_partials(name, q, dq, rng.uniform(-1, 1, 3))
        assert relative_error(values["pinocchio"], values["ad-fwd"]) > 1e3 * PINOCCHIO_TOLERANCE, name
        assert relative_error(values["c"], values["ad-rev"]) < PINOCCHIO_TOLERANCE, name


@pytest.mark.slow
def test_the_panda_command_takes_the_numeric_routes(tmp_path):
    """The Panda, 7 joints: sympy skipped, the numeric routes agree (it took more than an
    hour before the size guard; now seconds, not asserted)."""
    pytest.importorskip("pinocchio")
    done = subprocess.run([sys.executable, "-m", "ctgen", "derivatives",
                           robot_data("panda_description/urdf/panda.urdf"), "--tip", "panda_hand", "--samples", "5",
                           "--json", "d.json"], cwd=tmp_path, capture_output=True, text=True, env=ctgen_env())
    assert done.returncode == 0, done.stdout + done.stderr
    assert "sympy route skipped: M has " in done.stdout and "all checks passed" in done.stdout
    data = json.loads((tmp_path / "d.json").read_text())
    assert [r["name"] for r in data["routes"] if r["ran"]] == NUMERIC_ROUTES


def test_central_difference_of_a_known_function():
    # d/dx (sin x0 x1, x1^3) = [[x1 cos(x0 x1), x0 cos(x0 x1)], [0, 3 x1^2]]
    x = np.array([0.3, -1.2])
    J = derivatives.central_difference(lambda v: np.array([np.sin(v[0] * v[1]), v[1] ** 3]), x)
    expected = np.array([[x[1] * np.cos(x[0] * x[1]), x[0] * np.cos(x[0] * x[1])], [0, 3 * x[1] ** 2]])
    np.testing.assert_allclose(J, expected, atol=1e-9)


def test_a_disagreeing_pair_fails():
    from ctgen.common.verification import Check

    result = Check("dN_dq", "sympy vs c", derivatives._tolerance("dN_dq", "sympy", "c"))
    result.record(1e-9)
    assert not result.passed
    result = Check("dN_dq", "sympy vs fd", derivatives._tolerance("dN_dq", "sympy", "fd"))
    result.record(1e-9)
    assert result.passed
    # through a solve with M each route rounds in its own way: cond(M) eps, not eps
    result = Check("fd_derivatives", "ad-fwd vs c", derivatives._tolerance("fd_derivatives", "ad-fwd", "c"))
    result.record(1e-11)
    assert result.passed and result.tolerance == PINOCCHIO_TOLERANCE


def test_command_on_egeland3(tmp_path):
    done = subprocess.run([sys.executable, "-m", "ctgen", "derivatives", "egeland3", "--samples", "5"], cwd=tmp_path,
                          capture_output=True, text=True, env=ctgen_env())
    assert done.returncode == 0, done.stdout + done.stderr
    assert "all checks passed" in done.stdout and re.search(r"^lin_F +fd vs c ", done.stdout, re.MULTILINE)
    assert re.search(r"^fd_derivatives +sympy vs c ", done.stdout, re.MULTILINE)
