"""dynamics.crba: M(q) by the composite-rigid-body algorithm, against Newton-Euler's columns,
Lagrange's M (exactly, in sympy) and Pinocchio's crba."""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from conftest import arm_spec

from ctgen.analysis import pinocchio_reference
from ctgen.common.verification import EXACT_TOLERANCE
from ctgen.dynamics import crba, newton_euler
from ctgen.dynamics.algebra import CasadiAlgebra, SympyAlgebra
from ctgen.dynamics.chain import chain_from_spec
from ctgen.dynamics.lagrange import link_inertia


@functools.cache
def _functions(robot: str):
    """M by the CRBA and tau = RNEA(q, 0, a) without gravity and friction, as CasADi Functions."""
    s = arm_spec(robot)
    chain = chain_from_spec(s)
    q, dq, a = ca.SX.sym("q", s.nq), ca.SX.sym("dq", s.nq), ca.SX.sym("a", s.nq)
    algebra = CasadiAlgebra(q, dq, {s.symbols[k]: v for k, v in s.parameters})
    M = ca.Function("M", [q], [crba.inertia_matrix(chain, algebra)])
    rnea = ca.Function("rnea", [q, a], [newton_euler.inverse_dynamics(chain, algebra, a, gravity=False, friction=False,
                                                                      moving=False)])
    armature = np.array([float(sp.sympify(x).subs({s.symbols[k]: v for k, v in s.parameters}))
                         for x in chain.armature])
    return s, M, rnea, armature


@pytest.mark.parametrize("robot", ["planar2", "puma560", "stanford", "double_pendulum", "panda", "ur5"])
def test_columns_are_newton_euler_at_rest(robot):
    # identity: column i of M = RNEA(q, 0, e_i) without gravity (+ the armature on the diagonal)
    s, M, rnea, armature = _functions(robot)
    rng = np.random.default_rng(11)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, s.nq)
        expected = np.column_stack([np.asarray(rnea(q, e)).ravel() for e in np.eye(s.nq)]) + np.diag(armature)
        got = np.asarray(M(q))
        assert np.abs(got - expected).max() <= EXACT_TOLERANCE * np.abs(expected).max()
        np.testing.assert_array_equal(got, got.T)


@pytest.mark.parametrize("robot", ["planar2", "double_pendulum"])
def test_equals_the_lagrange_inertia_exactly_in_sympy(robot):
    # the same algorithm over sympy: CRBA's M minus Lagrange's simplifies to zero
    chain = chain_from_spec(arm_spec(robot))
    algebra = SympyAlgebra(chain.nq)
    difference = crba.inertia_matrix(chain, algebra) - link_inertia(chain, algebra)[1]
    assert sp.simplify(difference) == sp.zeros(chain.nq, chain.nq)


@pytest.mark.parametrize("robot", ["panda", "ur5", "puma560"])
def test_against_pinocchio_crba(robot):
    s = arm_spec(robot, friction=False)
    reference = pinocchio_reference.reference_for(s)
    _, M, _, _ = _functions(robot)
    rng = np.random.default_rng(12)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, s.nq)
        expected = reference.M(q)
        assert np.abs(np.asarray(M(q)) - expected).max() <= EXACT_TOLERANCE * np.abs(expected).max()


def test_signed_permutations_are_recognised():
    assert crba.is_signed_permutation(ca.SX(np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])))
    assert not crba.is_signed_permutation(ca.SX(np.array([[4.9e-12, 0, 1], [0, 1, 0], [-1, 0, 4.9e-12]])))
    assert not crba.is_signed_permutation(ca.SX.sym("R", 3, 3))
    assert crba.is_signed_permutation(sp.eye(3)) and not crba.is_signed_permutation(sp.eye(3) * sp.Symbol("a"))
