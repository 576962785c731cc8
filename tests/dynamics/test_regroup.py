"""dynamics.regroup: each body's part its joint cannot turn, moved to the parent. The torques
must not change: against Pinocchio's rnea and crba (the physical bodies), Lagrange's
equations exactly in sympy, and the numerical base parameters of Gautier's method."""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from conftest import arm_spec

from ctgen.common.verification import EXACT_TOLERANCE
from ctgen.dynamics import crba, newton_euler, regroup
from ctgen.dynamics.algebra import CasadiAlgebra, SympyAlgebra
from ctgen.dynamics.base_parameters import base_parameters
from ctgen.dynamics.chain import chain_from_spec
from ctgen.dynamics.lagrange import lagrange
from ctgen.dynamics.regressor import standard_values
from ctgen.verify import pinocchio_reference

ARMS = ["puma560", "stanford", "panda", "ur5"]


def _values(s) -> dict:
    return {s.symbols[k]: v for k, v in s.parameters}


@functools.cache
def _functions(robot: str, friction: bool):
    """id and M with the regrouped parameters and with the chain's own, as CasADi Functions."""
    s = arm_spec(robot, friction=friction)
    chain = chain_from_spec(s)
    q, dq, a = ca.SX.sym("q", s.nq), ca.SX.sym("dq", s.nq), ca.SX.sym("a", s.nq)
    algebra = CasadiAlgebra(q, dq, _values(s))
    regrouped = regroup.regrouped_bodies(chain, _values(s), algebra.constant)
    out = {}
    for label, standard in (("regrouped", regrouped), ("own", None)):
        out[label] = (
            ca.Function("id", [q, dq, a], [newton_euler.inverse_dynamics(chain, algebra, a, standard=standard)]),
            ca.Function("M", [q], [crba.inertia_matrix(chain, algebra, standard)]),
        )
    return s, chain, out


def _close(got, expected) -> bool:
    got, expected = (np.asarray(x, dtype=float).ravel() for x in (got, expected))
    return np.abs(got - expected).max() <= EXACT_TOLERANCE * np.abs(expected).max()


@pytest.mark.parametrize("robot", ["panda", "ur5", "puma560"])
def test_regrouped_rnea_and_crba_are_pinocchios(robot):
    s, _, functions = _functions(robot, False)
    reference = pinocchio_reference.reference_for(s)
    id_, M = functions["regrouped"]
    rng = np.random.default_rng(21)
    for _ in range(10):
        q, dq, a = (rng.uniform(-np.pi, np.pi, s.nq) for _ in range(3))
        assert _close(id_(q, dq, a), reference.id(q, dq, a))
        assert _close(M(q), reference.M(q))


@pytest.mark.parametrize("robot", ARMS)
def test_regrouped_torques_are_the_chains_own_with_friction(robot):
    # friction and armature are not regrouped, and must come through unchanged
    s, _, functions = _functions(robot, True)
    rng = np.random.default_rng(22)
    for _ in range(10):
        q, dq, a = (rng.uniform(-np.pi, np.pi, s.nq) for _ in range(3))
        assert _close(functions["regrouped"][0](q, dq, a), functions["own"][0](q, dq, a))


@pytest.mark.parametrize("robot", ARMS)
def test_regrouped_parameters_have_the_same_base_parameters(robot):
    # Gautier's numerical base parameters (QR of the stacked regressor, a different method)
    # are a function of the torques alone, so both parameter sets must give the same beta
    s = arm_spec(robot)
    chain = chain_from_spec(s)
    values = _values(s)
    base = base_parameters(chain, values, exact=False)
    own = standard_values(chain, values)
    parameters = regroup.regrouped_parameters(chain, values)
    # theta's order (ctgen.dynamics.regressor.BODY_FIELDS): m, h, Ixx Ixy Iyy Ixz Iyz Izz; then per joint
    inertia_entries = ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2))
    regrouped = np.array([float(x) for body, *_ in parameters
                          for x in (body.mass, *body.first_moment, *(body.inertia[r, c] for r, c in inertia_entries))]
                         + [float(x) for _, *joint in parameters for x in joint])
    assert len(regrouped) == len(own)
    projection = base.projection(values)
    np.testing.assert_allclose(projection @ regrouped, projection @ own, rtol=0, atol=1e-12 * np.abs(own).max())


@pytest.mark.parametrize("robot", ARMS)
def test_nothing_a_joint_cannot_turn_is_left_on_its_body(robot):
    # what remains of each revolute body has no invariant part: mass 0, first moment
    # across the axis, and (coordinate axes) the chosen diagonal entry 0
    s = arm_spec(robot)
    chain = chain_from_spec(s)
    bodies = newton_euler.joint_bodies(chain, lambda v: v)
    for body, (inertial, *_) in zip(bodies, regroup.regrouped_parameters(chain, _values(s))):
        if not body.revolute:
            continue
        left = regroup.invariant_part(inertial, body.axis)
        assert left.mass == 0
        assert all(x == 0 for x in left.first_moment) and all(x == 0 for x in left.inertia)


def test_regrouping_is_exact_in_sympy():
    # over symbols (no numbers put in), the regrouped recursion is Lagrange's inverse
    # dynamics identically: the move is an identity, not a fit
    s = arm_spec("double_pendulum")
    chain = chain_from_spec(s)
    algebra = SympyAlgebra(chain.nq)
    a = sp.Matrix(sp.symbols("a0:2"))
    standard = regroup.regrouped_parameters(chain, {})
    assert any(body.mass == 0 for body, *_ in standard)  # something moved
    tau = newton_euler.inverse_dynamics(chain, algebra, a, standard=standard)
    dyn = lagrange(chain, tuple(s.symbols.values()), algebra)
    assert sp.simplify(tau - (dyn.M * a + dyn.N)) == sp.zeros(chain.nq, 1)


@pytest.mark.parametrize("robot, before, after", [("ur5", 545, 420), ("puma560", 582, 447)])
def test_regrouped_rnea_is_smaller(robot, before, after):
    _, _, functions = _functions(robot, True)
    assert functions["own"][0].n_instructions() == before
    assert functions["regrouped"][0].n_instructions() == after

