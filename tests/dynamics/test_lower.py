"""Dynamics, lower (ctgen.dynamics.lower): sympy to CasADi SX, numerically exact and with shared subexpressions."""

from __future__ import annotations

import casadi as ca
import numpy as np
import sympy as sp

from ctgen.dynamics.lower import SINCOS_COST, Lowering, fewer_trig_calls, lower_matrices, trig_cost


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


def test_trig_cost_counts_angles_and_pairs():
    q1, q2 = sp.symbols("q1 q2", real=True)
    assert trig_cost([sp.cos(q1) + sp.cos(q1 + q2), sp.sin(q2)]) == 3
    assert trig_cost([sp.cos(q1) * sp.sin(q1), sp.cos(q1) ** 2]) == SINCOS_COST
    assert trig_cost([q1 * q2]) == 0


def test_angle_sums_are_expanded_only_when_that_saves_libm_calls():
    q1, q2, q3 = sp.symbols("q1 q2 q3", real=True)
    # planar2's N: cos q1, cos(q1 + q2), sin q2 (3) -> sincos q1, sincos q2 (2.6)
    N = sp.Matrix([9.8 * (2 * sp.cos(q1) + sp.cos(q1 + q2)) - sp.sin(q2), 9.8 * sp.cos(q1 + q2)])
    expanded = fewer_trig_calls(N)
    assert all(not a.args[0].is_Add for a in sp.Matrix(expanded).atoms(sp.sin, sp.cos))
    assert trig_cost(list(expanded)) == 2 * SINCOS_COST
    # its G alone, cos q1 and cos(q1 + q2) (2), would cost 2.6 expanded: kept as it is
    G = sp.Matrix([2 * sp.cos(q1) + sp.cos(q1 + q2)])
    assert fewer_trig_calls(G) == G
    # three angles, all their sines and cosines already needed: expanded, and equal
    M = sp.Matrix([sp.cos(q1 + q2 + q3) + sp.sin(q1) + sp.cos(q1) + sp.sin(q2) * sp.cos(q2) + sp.sin(q3) * sp.cos(q3)])
    out = fewer_trig_calls(M)
    assert out != M
    rng = np.random.default_rng(3)
    for _ in range(5):
        point = dict(zip((q1, q2, q3), rng.uniform(-3, 3, 3)))
        assert abs(float(out[0].subs(point)) - float(M[0].subs(point))) < 1e-14
