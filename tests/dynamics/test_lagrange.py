"""Dynamics, Lagrange (ctgen.dynamics.lagrange): the derivation against the textbook and against rigid-body identities."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import sympy as sp
from conftest import ctgen_env
from specs import IDENTIFIED_PLANAR2, PRISMATIC_XY, SPATIAL_ARM

from ctgen import spec
from ctgen.dynamics import chain as model
from ctgen.dynamics import lagrange as derive
from ctgen.verify.numeric_reference import NewtonEuler


def _book_planar2(symbols, q, dq):
    """Lewis et al., Example 3.4-1, equation (1), typed in from the book."""
    m1, m2, a1, a2, g = (symbols[k] for k in ("m1", "m2", "a1", "a2", "g"))
    q1, q2 = q
    dq1, dq2 = dq
    M = sp.Matrix([
        [(m1 + m2) * a1**2 + m2 * a2**2 + 2 * m2 * a1 * a2 * sp.cos(q2), m2 * a2**2 + m2 * a1 * a2 * sp.cos(q2)],
        [m2 * a2**2 + m2 * a1 * a2 * sp.cos(q2), m2 * a2**2],
    ])
    V = sp.Matrix([-m2 * a1 * a2 * (2 * dq1 * dq2 + dq2**2) * sp.sin(q2), m2 * a1 * a2 * dq1**2 * sp.sin(q2)])
    G = sp.Matrix([(m1 + m2) * g * a1 * sp.cos(q1) + m2 * g * a2 * sp.cos(q1 + q2), m2 * g * a2 * sp.cos(q1 + q2)])
    return M, V, G


def _numeric(robot, dyn, matrices):
    """numpy functions f(q, dq, p) of sympy matrices (cse keeps lambdify fast)."""
    args = (list(dyn.q), list(dyn.dq), list(robot.symbols.values()))
    return [sp.lambdify(args, m, "numpy", cse=True) for m in matrices]


def _lagrange(robot):
    return derive.lagrange(model.chain_from_spec(robot), tuple(robot.symbols.values()))


def test_planar2_equals_book_equation_1_symbolically(planar2_spec):
    dyn = _lagrange(planar2_spec)
    M, V, G = _book_planar2(planar2_spec.symbols, dyn.q, dyn.dq)
    assert sp.simplify(dyn.M - M) == sp.zeros(2, 2)
    assert sp.simplify(dyn.V - V) == sp.zeros(2, 1)
    assert sp.simplify(dyn.G - G) == sp.zeros(2, 1)
    assert dyn.F == sp.zeros(2, 1)
    assert sp.simplify(dyn.N - (V + G)) == sp.zeros(2, 1)


def test_simplified_form_is_the_same_dynamics(planar2_spec):
    dyn = _lagrange(planar2_spec)
    tidy = derive.simplified(dyn)
    for a, b in [(dyn.M, tidy.M), (dyn.C, tidy.C), (dyn.G, tidy.G), (dyn.N, tidy.N)]:
        assert sp.simplify(a - b) == sp.zeros(*a.shape)


def test_an_identified_arm_with_a_payload_derives_in_bounded_time(tmp_path):
    """``ctgen derive`` of such a spec with ``--payload 50`` took 7.5 minutes, in trigsimp
    over decimals of entries of 1200 operations (now kept expanded: TRIGSIMP_MAX_OPS)."""
    path = tmp_path / "identified.toml"
    path.write_text(IDENTIFIED_PLANAR2)
    done = subprocess.run([sys.executable, "-m", "ctgen", "derive", str(path), "--payload", "50"],
                          capture_output=True, text=True, timeout=300, env=ctgen_env())
    assert done.returncode == 0 and done.stdout.startswith("identified: M(q) qdd"), done.stderr


def test_simplified_form_of_decimals_is_the_same_dynamics():
    """The identified arm's decimals go through trigsimp as fractions and come back: the
    simplified M, C and G equal the derived ones at random states to rounding."""
    robot = spec.parse(IDENTIFIED_PLANAR2.encode(), "identified.toml")
    dyn = _lagrange(robot)
    tidy = derive.simplified(dyn)
    assert tidy.M.atoms(sp.Float) and not tidy.M.atoms(sp.Rational) - tidy.M.atoms(sp.Integer, sp.Float)
    raw, simple = (_numeric(robot, dyn, [d.M, d.C, d.G]) for d in (dyn, tidy))
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, dq = rng.uniform(-3, 3, (2, 2))
        for a, b in zip(raw, simple):
            np.testing.assert_allclose(np.array(b(q, dq, []), float), np.array(a(q, dq, []), float),
                                       rtol=1e-12, atol=1e-14)


def test_spatial_arm_matches_newton_euler():
    """A 3-D arm with offsets, tilted axes, a prismatic joint, inertia, friction, armature:
    Lagrange (sympy, lambdified) against the numeric recursive Newton-Euler."""
    robot = spec.parse(SPATIAL_ARM, "spatial3.toml")
    dyn = _lagrange(robot)
    p = [v for _, v in robot.parameters]
    M, N = _numeric(robot, dyn, [dyn.M, dyn.N])
    ne = NewtonEuler(robot)
    rng = np.random.default_rng(7)
    for _ in range(30):
        q, dq, qdd = rng.uniform(-1.5, 1.5, (3, 3))
        tau_lagrange = np.asarray(M(q, dq, p), float) @ qdd + np.asarray(N(q, dq, p), float).ravel()
        np.testing.assert_allclose(tau_lagrange, ne.inverse_dynamics(q, dq, qdd), rtol=1e-11, atol=1e-11)


def test_identities_of_the_derivation():
    """G is the gradient of P, M is the Hessian of T in dq, and Mdot - 2C is skew."""
    robot = spec.parse(SPATIAL_ARM, "spatial3.toml")
    dyn = _lagrange(robot)
    q, dq = dyn.q, dyn.dq
    gradient = sp.Matrix([dyn.potential.diff(qi) for qi in q])
    hessian = sp.hessian(dyn.kinetic, dq)
    M_dot = sum((dyn.M.diff(q[i]) * dq[i] for i in range(3)), sp.zeros(3, 3))
    S = M_dot - 2 * dyn.C
    residuals = _numeric(robot, dyn, [gradient - dyn.G, hessian - dyn.M, S + S.T, dyn.C * dq - dyn.V])
    p = [v for _, v in robot.parameters]
    rng = np.random.default_rng(3)
    for _ in range(20):
        q_value, dq_value = rng.uniform(-2, 2, (2, 3))
        for f in residuals:
            residual = f(q_value, dq_value, p)
            assert np.max(np.abs(np.asarray(residual, float))) < 1e-12


def test_prismatic_cartesian_closed_form():
    """Two perpendicular prismatic joints carrying a mass: M = diag(m1 + m2, m2), G = (m1+m2) g, 0."""
    robot = spec.parse(PRISMATIC_XY, "xy.toml")
    dyn = _lagrange(robot)
    assert dyn.M == sp.diag(5, 2)
    assert sp.simplify(dyn.G - sp.Matrix([5 * 9.8, 0])) == sp.zeros(2, 1)
    assert dyn.V == sp.zeros(2, 1)
    assert dyn.F[1] == 0.5 * dyn.dq[1] + 0.1 * sp.sign(dyn.dq[1])
