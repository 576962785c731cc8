"""Dynamics, lower (ctgen.dynamics.lower): sympy to CasADi SX, numerically exact and with shared subexpressions."""

from __future__ import annotations

import casadi as ca
import numpy as np
import sympy as sp

from ctgen.dynamics.lower import Lowering, lower_matrices


def test_lowering_evaluates_like_sympy():
    x, y, p = sp.symbols("x y p", real=True)
    exprs = [sp.sin(x) ** 2 * sp.cos(y) - p / 3, sp.sqrt(x**2 + 1) * sp.exp(-y) + x**-2,
             sp.atan2(y, x) + sp.Abs(x - y) + sp.sign(y) * sp.tan(x) + x**5, sp.pi * x**sp.Rational(-1, 2)]
    X, Y = ca.SX.sym("X"), ca.SX.sym("Y")
    lowering = Lowering({x: X, y: Y, p: 2.5})
    f = ca.Function("f", [X, Y], [ca.vertcat(*[lowering(e) for e in exprs])])
    for xv, yv in [(0.7, -0.3), (1.9, 2.2)]:
        expected = [float(e.subs({x: xv, y: yv, p: 2.5})) for e in exprs]
        np.testing.assert_allclose(np.asarray(f(xv, yv)).ravel(), expected, rtol=1e-14)


def test_common_subexpressions_are_computed_once():
    """cos(q1 + q2) appears in four entries; the SX graph evaluates it once."""
    q1, q2 = sp.symbols("q1 q2", real=True)
    c = sp.cos(q1 + q2)
    matrix = sp.Matrix([[c * 2, c + 1], [c * q1, c ** 2]])
    Q = ca.SX.sym("q", 2)
    (lowered,) = lower_matrices([matrix], {q1: Q[0], q2: Q[1]})
    f = ca.Function("f", [Q], [lowered])
    n_cos = sum(1 for k in range(f.n_instructions()) if f.instruction_id(k) == ca.OP_COS)
    assert n_cos == 1
    np.testing.assert_allclose(np.asarray(f([0.3, 0.4])), np.cos(0.7) * np.array([[2, 1 + 1 / np.cos(0.7)],
                                                                                  [0.3, np.cos(0.7)]]), rtol=1e-15)


def test_matrices_keep_their_shape_and_order():
    a, b = sp.symbols("a b")
    m = sp.Matrix([[a, b, 1], [2, a * b, 3]])
    (lowered,) = lower_matrices([m], {a: 5.0, b: 7.0})
    np.testing.assert_array_equal(np.asarray(ca.DM(lowered)), [[5, 7, 1], [2, 35, 3]])
