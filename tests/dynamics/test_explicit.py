"""Explicit-dynamics specs: the [dynamics] table gives the same Dynamics the chain path does."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import reference_egeland3 as paper
import sympy as sp
from conftest import ctgen_env
from specs import EXPLICIT_MASS_MATRIX, LAGRANGIAN_PLANAR2, replaced

from ctgen import spec
from ctgen.common.errors import SpecError
from ctgen.dynamics.explicit import POTENTIAL_MAX_TRIG_POWER, potential_from_gravity, trig_power
from ctgen.dynamics.symbolic import sympy_dynamics

# Two evaluations of the same closed-form expressions in double precision.
SAME_FORMULA_TOLERANCE = 1e-12


def _numeric(matrix, dyn, spec_, q, dq=None):
    values = {**spec_.parameter_values, **dict(zip(dyn.q, q))}
    if dq is not None:
        values.update(dict(zip(dyn.dq, dq)))
    return np.array(matrix.subs(values).evalf(), dtype=float)


@pytest.mark.parametrize("name,corrected", [("egeland3", False), ("egeland3c", True)])
def test_egeland_specs_are_the_paper_equations(name, corrected):
    robot = spec.load(name)
    dyn = sympy_dynamics(robot)
    rng = np.random.default_rng(4)
    for _ in range(5):
        q, dq = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-2, 2, 3)
        np.testing.assert_allclose(_numeric(dyn.M, dyn, robot, q), paper.inertia(q, corrected),
                                   rtol=SAME_FORMULA_TOLERANCE, atol=SAME_FORMULA_TOLERANCE)
        # ctgen's N is minus the paper's n (M qdd + N = tau versus M qdd = n + tau)
        np.testing.assert_allclose(_numeric(dyn.N, dyn, robot, q, dq).ravel(), -paper.nonlinear(q, dq, corrected),
                                   rtol=SAME_FORMULA_TOLERANCE, atol=1e-10)


def test_lagrangian_form_gives_the_chain_dynamics_of_planar2():
    explicit = sympy_dynamics(spec.parse(LAGRANGIAN_PLANAR2, "lagrange2.toml"))
    chain = sympy_dynamics(spec.load("planar2"))
    for a, b in ((explicit.M, chain.M), (explicit.N, chain.N), (explicit.G, chain.G)):
        assert (a - b).applyfunc(lambda e: sp.simplify(sp.expand_trig(e))) == sp.zeros(*a.shape)


def test_potential_from_gravity_integrates_a_gradient():
    q = sp.Matrix(sp.symbols("q1:4", real=True))
    P = 3 * sp.sin(q[1]) + 2 * sp.sin(q[1] + q[2]) + q[0] * 0
    G = sp.Matrix([P.diff(v) for v in q])
    assert sp.simplify(potential_from_gravity(G, q) - P) == 0


# Each case breaks one field of specs.EXPLICIT_MASS_MATRIX.
def test_trig_power_counts_the_sines_and_cosines_of_a_product():
    q2, q3, m = sp.symbols("q2 q3 m", real=True)
    assert trig_power(m * sp.cos(q2) ** 3 * sp.sin(q3)) == 4
    assert trig_power(m ** 5 * q2) == 0
    assert trig_power(sp.cos(q2 + q3) ** 64) == 64


def test_potential_from_gravity_gives_none_past_its_bound_before_integrating(monkeypatch):
    """(M3 + cos(q2 + q3))**64 expands to powers of cos up to 64, which sympy's integrate
    takes minutes over: no potential, decided before any integral (counted, not timed)."""
    q = sp.Matrix(sp.symbols("q1:4", real=True))
    M3 = sp.Symbol("M3", real=True)
    G = sp.Matrix([0, 0, (M3 + sp.cos(q[1] + q[2])) ** 64])
    with monkeypatch.context() as patch:
        patch.setattr(sp, "integrate", lambda *args: pytest.fail("integrated past the bound"))
        assert potential_from_gravity(G, q) is None
    # at the bound itself the potential is there, and its gradient is G
    G = sp.Matrix([0, 0, (M3 + sp.cos(q[1] + q[2])) ** POTENTIAL_MAX_TRIG_POWER]).applyfunc(sp.expand)
    P = potential_from_gravity(G, q)
    assert sp.simplify(P.diff(q[2]) - G[2]) == 0


@pytest.mark.parametrize("edit,field", [
    (("convention = \"M qdd + N = tau\"", "convention = \"M qdd = tau + N\""), "dynamics.convention"),
    (("M = [[\"a\", 0], [0, \"a\"]]", "M = [[\"a\", 0]]"), "dynamics.M"),
    (("N = [\"0\", \"a*dq1\"]", "n = [\"0\", \"a*dq1\"]"), "dynamics.n"),
    (("M = [[\"a\", 0], [0, \"a\"]]", "M = [[\"a*dq1\", 0], [0, \"a\"]]"), "dynamics.M[0][0]"),
    (("a = 1.0", "q1 = 1.0"), "parameters.q1"),
    (("form = \"mass_matrix\"", "form = \"mass_matrix\"\nextra = 1"), "dynamics.extra"),

    (("name = \"mass_matrix2\"", "name = \"mass_matrix2\"\ngravity = [0, 0, -9.8]"), "gravity"),
    (("N = [\"0\", \"a*dq1\"]", "N = [\"0\", \"b*dq1\"]"), "dynamics.N[1]"),
])
def test_bad_explicit_specs_name_the_field(edit, field):
    text = replaced(EXPLICIT_MASS_MATRIX, *edit)
    with pytest.raises(SpecError) as raised:
        spec.parse(text.encode(), "bad.toml")
    assert raised.value.field == field


@pytest.mark.parametrize("M", ["[[0, 0], [0, 0]]", '[["a", "a"], ["a", "a"]]', '[["a", 0], [0, "-a*cos(q2)**2"]]'])
def test_an_inertia_matrix_that_is_not_positive_definite_is_not_generated(M):
    """The reader keeps it (ctgen audit reports it); code generation refuses it: an all-zero
    or singular M generated before, and its fd divided by it."""
    from ctgen.codegen import pipeline

    robot = spec.parse(replaced(EXPLICIT_MASS_MATRIX, 'M = [["a", 0], [0, "a"]]', f"M = {M}").encode(), "bad.toml")
    with pytest.raises(SpecError, match="the inertia matrix is not positive definite at q = ") as raised:
        pipeline.generate(robot)
    assert raised.value.field == "dynamics.M"


def test_a_kinetic_energy_blind_to_a_joint_is_not_generated():
    """T without dq2: its Hessian in dq, the inertia matrix, is singular."""
    from ctgen.codegen import pipeline

    text = LAGRANGIAN_PLANAR2.replace(b'T = "m1/2*a1**2*dq1**2 + m2/2*(', b'T = "m1/2*a1**2*dq1**2 + 0*(')
    assert text != LAGRANGIAN_PLANAR2
    with pytest.raises(SpecError, match="the inertia matrix is not positive definite") as raised:
        pipeline.generate(spec.parse(text, "blind.toml"))
    assert raised.value.field == "dynamics.T"


def test_bad_explicit_spec_on_the_command_line_is_one_line_exit_2(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(replaced(EXPLICIT_MASS_MATRIX, "M = [[\"a\", 0], [0, \"a\"]]", "M = [[\"a\", 0]]"))
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "ctgen", "generate", str(path), "-o", str(out)],
                          capture_output=True, text=True, env=ctgen_env())
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "bad.toml: dynamics.M:" in done.stderr
    assert not out.exists()
