"""dynamics.aba: forward dynamics by the articulated-body algorithm, against Newton-Euler's
inverse dynamics, the LDL^T solve with Lagrange's M and Pinocchio's aba."""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np
import pytest
from conftest import arm_spec

from ctgen.codegen.functions import ldl_solve
from ctgen.common.verification import EXACT_TOLERANCE, SCALE_FLOOR
from ctgen.dynamics import aba, newton_euler
from ctgen.dynamics.algebra import CasadiAlgebra
from ctgen.dynamics.chain import chain_from_spec
from ctgen.dynamics.lagrange import lagrange
from ctgen.verify import pinocchio_reference

#: An LDL^T or ABA solve loses about cond(M) eps: the arms' M at the states drawn below
#: have condition numbers up to about 1e3, hence 1e3 times the tolerance of exact forms.
SOLVE_TOLERANCE = 1e3 * EXACT_TOLERANCE


@functools.cache
def _functions(robot: str, friction: bool = True):
    """fd by the ABA, tau by RNEA and fd by an LDL^T solve with Lagrange's M and N (SX)."""
    s = arm_spec(robot, friction)
    chain = chain_from_spec(s)
    q, dq, x = ca.SX.sym("q", s.nq), ca.SX.sym("dq", s.nq), ca.SX.sym("x", s.nq)
    algebra = CasadiAlgebra(q, dq, {s.symbols[k]: v for k, v in s.parameters})
    fd = ca.Function("fd", [q, dq, x], [aba.forward_dynamics(chain, algebra, x)])
    rnea = ca.Function("id", [q, dq, x], [newton_euler.inverse_dynamics(chain, algebra, x)])
    dyn = lagrange(chain, (), algebra)
    ldl = ca.Function("ldl", [q, dq, x], [ldl_solve(dyn.M, x - dyn.N)])
    return s, fd, rnea, ldl


def _close(got, expected, tolerance) -> bool:
    return np.abs(np.asarray(got).ravel() - np.ravel(expected)).max() <= tolerance * max(np.abs(expected).max(), SCALE_FLOOR)


@pytest.mark.parametrize("robot", ["planar2", "puma560", "stanford", "double_pendulum", "panda", "ur5"])
def test_inverts_newton_euler(robot):
    # identity: fd(q, dq, id(q, dq, a)) = a, friction and armature included
    s, fd, rnea, _ = _functions(robot)
    rng = np.random.default_rng(21)
    for _ in range(5):
        q, dq, a = rng.uniform(-np.pi, np.pi, s.nq), rng.uniform(-2, 2, s.nq), rng.uniform(-5, 5, s.nq)
        assert _close(fd(q, dq, rnea(q, dq, a)), a, SOLVE_TOLERANCE)


@pytest.mark.parametrize("robot", ["planar2", "puma560", "double_pendulum"])
def test_equals_the_solve_with_lagrange_inertia(robot):
    s, fd, _, ldl = _functions(robot)
    rng = np.random.default_rng(22)
    for _ in range(5):
        q, dq, tau = rng.uniform(-np.pi, np.pi, s.nq), rng.uniform(-2, 2, s.nq), rng.uniform(-20, 20, s.nq)
        expected = np.asarray(ldl(q, dq, tau)).ravel()
        assert _close(fd(q, dq, tau), expected, SOLVE_TOLERANCE)


@pytest.mark.parametrize("robot", ["panda", "ur5", "puma560"])
def test_against_pinocchio_aba(robot):
    s, fd, _, _ = _functions(robot, friction=False)
    s = pinocchio_reference.without_friction(s)
    reference = pinocchio_reference.reference_for(s)
    rng = np.random.default_rng(23)
    for _ in range(10):
        q, dq, tau = rng.uniform(-np.pi, np.pi, s.nq), rng.uniform(-2, 2, s.nq), rng.uniform(-20, 20, s.nq)
        expected = reference.fd(q, dq, tau)
        assert _close(np.asarray(fd(q, dq, tau)).ravel(), expected, SOLVE_TOLERANCE)
