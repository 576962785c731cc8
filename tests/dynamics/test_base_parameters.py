"""Base parameters: counts against the numerical rank of Pinocchio's regressor, the planar
arm's closed form, exact coefficients, and ``ctgen derive --base-parameters``."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import sympy as sp
from conftest import PANDA, UR5, ctgen_env, robot_data

from ctgen import commands, spec
from ctgen.common.verification import EXACT_TOLERANCE, random_states, relative_error
from ctgen.dynamics import base_parameters as bp
from ctgen.dynamics.chain import chain_from_spec
from ctgen.verify import pinocchio_reference

#: Singular values of a unit-column stack above this count towards its rank: exact
#: dependencies leave rounding (1e-15), excited parameters stand above 1e-3 here. Columns
#: whose norm is below it relative to the largest are zero (rounding of a structural zero).
RANK_CUTOFF = 1e-9


def _pinocchio_rank(robot, samples: int = 150) -> tuple[int, int]:
    """(rank of Pinocchio's body regressor, rank with viscous, Coulomb and armature columns
    dq_i, sign(dq_i), ddq_i appended), over seeded random states."""
    ref = pinocchio_reference.reference_for(pinocchio_reference.without_friction(robot))
    n = robot.nq
    rows, joints = [], []
    for q, dq, ddq, _ in random_states(n, samples, seed=11):
        rows.append(ref.pin.computeJointTorqueRegressor(ref.model, ref.data, ref.config(q), dq, ddq).copy())
        joints.append(np.hstack([np.diag(dq), np.diag(np.sign(dq)), np.diag(ddq)]))

    def rank(W):
        norms = np.linalg.norm(W, axis=0)
        W = W[:, norms > RANK_CUTOFF * norms.max()]
        singular = np.linalg.svd(W / np.linalg.norm(W, axis=0), compute_uv=False)
        return int(np.sum(singular > RANK_CUTOFF * singular[0]))

    bodies = np.vstack(rows)
    return rank(bodies), rank(np.hstack([bodies, np.vstack(joints)]))


ROBOTS = {
    "panda": lambda: spec.load(robot_data(PANDA), selection=spec.ChainSelection(tip="panda_hand")),
    "ur5": lambda: spec.load(robot_data(UR5)),
    "puma560": lambda: spec.load("puma560"),
    "planar2": lambda: spec.load("planar2"),
}


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_count_is_the_rank_of_pinocchios_regressor(name):
    robot = ROBOTS[name]()
    base = bp.base_parameters(chain_from_spec(robot), robot.parameter_values)
    bodies, total = _pinocchio_rank(robot)
    assert base.count == total
    # the body parameters alone: those base parameters whose leading column is a body's
    body_columns = sum(1 for j in base.independent if j < 10 * robot.nq)
    assert body_columns == bodies


def test_planar2_has_the_classical_base_parameters():
    """Two-link planar arm moving in the plane of gravity (closed form, e.g. Khalil and
    Dombre, Modeling, Identification and Control of Robots, 12.4): link 1 turns about a
    fixed axis, so its mass, mz and the inertia terms other than Izz are invisible and
    link 2's mass folds into it through the joint-2 offset a1; link 2 keeps mx, my, Izz;
    with friction and armature (armature 1 folds into Izz1): 6 + 5 = 11."""
    robot = spec.load("planar2")
    base = bp.base_parameters(chain_from_spec(robot), robot.parameter_values)
    assert base.exact and base.count == 11
    s = {name: sp.Symbol(name) for name in base.standard}
    a1 = robot.symbols["a1"]
    expected = {
        "mx1R": s["mx1"] + a1 * s["m2"], "my1": s["my1"], "Izz1R": s["Izz1"] + s["Ia1"] + a1 ** 2 * s["m2"],
        "mx2": s["mx2"], "my2": s["my2"], "Izz2": s["Izz2"],
        "fv1": s["fv1"], "fc1": s["fc1"], "fv2": s["fv2"], "fc2": s["fc2"], "Ia2": s["Ia2"],
    }
    got = dict(zip(base.names, base.expressions()))
    assert got.keys() == expected.keys()
    for name, expression in expected.items():
        assert sp.expand(got[name] - expression) == 0, name
    assert set(base.unidentifiable()) == {"m1", "mz1", "Ixx1", "Ixy1", "Iyy1", "Ixz1", "Iyz1",
                                          "mz2", "Ixx2", "Ixy2", "Iyy2", "Ixz2", "Iyz2"}


def test_exact_coefficients_hold_at_other_parameter_values():
    """The symbolic K of planar2 is right for any a1, not only the nominal one: the regressor
    of an arm with a1 = 0.37 satisfies Y2 = Y1 K(a1 = 0.37)."""
    robot = spec.load("planar2")
    chain = chain_from_spec(robot)
    base = bp.base_parameters(chain, robot.parameter_values)
    other = {**robot.parameter_values, robot.symbols["a1"]: 0.37, robot.symbols["a2"]: 1.9}
    K = base.numeric_coefficients(other)
    Y = bp.numeric_regressor(chain, other)
    for q, dq, ddq, _ in random_states(2, 20, seed=12):
        W = np.array(Y(q, dq, ddq))
        assert relative_error(W[:, list(base.independent)] @ K, W[:, list(base.dependent)]) < EXACT_TOLERANCE


def test_numeric_coefficients_reproduce_the_dependent_columns():
    robot = spec.load("stanford")
    chain = chain_from_spec(robot)
    base = bp.base_parameters(chain, robot.parameter_values)
    assert not base.exact
    K = base.numeric_coefficients(robot.parameter_values)
    Y = bp.numeric_regressor(chain, robot.parameter_values)
    for q, dq, ddq, _ in random_states(robot.nq, 20, seed=13):
        W = np.array(Y(q, dq, ddq))
        assert relative_error(W[:, list(base.independent)] @ K, W[:, list(base.dependent)]) < EXACT_TOLERANCE


def test_derive_prints_the_base_parameters(capsys):
    assert commands.main(["derive", "planar2", "--base-parameters"]) == 0
    out = capsys.readouterr().out
    assert "11 base parameters of 26 standard" in out
    assert "Izz1R = Ia1 + Izz1 + a1^2 m2" in out
    assert commands.main(["derive", "planar2", "--base-parameters", "--latex"]) == 0
    assert r"\beta_{3} &= Ia_{1} + Izz_{1} + a_{1}^{2} m_{2}" in capsys.readouterr().out


def test_derive_base_parameters_of_explicit_dynamics_is_one_line(capsys):
    assert commands.main(["derive", "egeland3", "--base-parameters"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no parameter regressor" in err


#: A hang probe, not a timing: the exact solve of a decimal gravity never ended (20 minutes
#: seen) and now takes a second; a loaded CI machine takes a few.
HANG_LIMIT = 120


def planar2_text(old: str, new: str) -> str:
    text = spec.builtin_text("planar2").decode()
    assert old in text
    return text.replace(old, new)


@pytest.mark.parametrize("old,new", [
    ('gravity = [0, "-g", 0]', "gravity = [0, -9.81, 0]"),
    ('gravity = [0, "-g", 0]', "gravity = [0, -9.80665, 0]"),
])
def test_a_decimal_gravity_gives_the_same_exact_base_parameters(tmp_path, old, new):
    """gravity = [0, -9.81, 0] hung ctgen derive --base-parameters (sympy's fraction-free
    solve over floating-point polynomials); the base parameters do not depend on g."""
    path = tmp_path / "planar2_981.toml"
    path.write_text(planar2_text(old, new))
    done = subprocess.run([sys.executable, "-m", "ctgen", "derive", str(path), "--base-parameters"],
                          capture_output=True, text=True, timeout=HANG_LIMIT, env=ctgen_env())
    assert done.returncode == 0, done.stderr
    assert "11 base parameters of 26 standard (exact in the spec's parameters)" in done.stdout
    assert "Izz1R = Ia1 + Izz1 + a1^2 m2" in done.stdout and "mx1R  = a1 m2 + mx1" in done.stdout


def test_a_decimal_length_is_exact_and_right():
    """A link length written as a decimal (a1 = 0.35 in the DH row, not a parameter) enters
    the exact solve as 7/20 and comes back as the number: Izz1R = Ia1 + Izz1 + 0.1225 m2,
    and the coefficients reproduce the dependent columns of the regressor."""
    robot = spec.parse(planar2_text('dh = { a = "a1"', "dh = { a = 0.35").encode(), "planar2_035.toml")
    chain = chain_from_spec(robot)
    base = bp.base_parameters(chain, robot.parameter_values)
    assert base.exact and base.count == 11
    names = dict(zip(base.names, base.readable()))
    assert names["Izz1R"] == "Ia1 + Izz1 + 0.1225 m2" and names["mx1R"] == "0.35 m2 + mx1"
    K = base.numeric_coefficients(robot.parameter_values)
    Y = bp.numeric_regressor(chain, robot.parameter_values)
    for q, dq, ddq, _ in random_states(2, 20, seed=14):
        W = np.array(Y(q, dq, ddq))
        assert relative_error(W[:, list(base.independent)] @ K, W[:, list(base.dependent)]) < EXACT_TOLERANCE


def test_the_exact_solve_is_bounded_before_it_starts(monkeypatch):
    """Beyond the bounds of SolveSize the coefficients are the double-precision ones, found
    without starting the solve: the same base parameters, not exact."""
    robot = spec.load("planar2")
    chain = chain_from_spec(robot)
    exact = bp.base_parameters(chain, robot.parameter_values)
    monkeypatch.setattr(bp, "EXACT_MAX_TERMS", 10)
    monkeypatch.setattr(bp.DomainMatrix, "solve_den", lambda *a: pytest.fail("the solve started"))
    numeric = bp.base_parameters(chain, robot.parameter_values)
    assert not numeric.exact and numeric.independent == exact.independent
    np.testing.assert_allclose(numeric.numeric_coefficients(robot.parameter_values),
                               exact.numeric_coefficients(robot.parameter_values), rtol=1e-12, atol=1e-12)
