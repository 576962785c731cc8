"""dynamics.crba: M(q) by the composite-rigid-body algorithm, against Newton-Euler's columns,
Lagrange's M (exactly, in sympy) and Pinocchio's crba."""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from conftest import arm_spec

from ctgen.common.verification import EXACT_TOLERANCE
from ctgen.dynamics import crba, newton_euler
from ctgen.dynamics.algebra import CasadiAlgebra, SympyAlgebra
from ctgen.dynamics.chain import chain_from_spec
from ctgen.dynamics.lagrange import link_inertia
from ctgen.verify import pinocchio_reference


def _sx_chain(robot: str):
    """(spec, chain, SX algebra over q and dq with the spec's numbers) of a test arm."""
    s = arm_spec(robot)
    return s, chain_from_spec(s), CasadiAlgebra(ca.SX.sym("q", s.nq), ca.SX.sym("dq", s.nq),
                                                {s.symbols[k]: v for k, v in s.parameters})


@functools.cache
def _functions(robot: str):
    """M by the CRBA and tau = RNEA(q, 0, a) without gravity and friction, as CasADi Functions."""
    s, chain, algebra = _sx_chain(robot)
    q, a = algebra.q, ca.SX.sym("a", s.nq)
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


@pytest.mark.parametrize("robot", ["panda", "ur5"])
def test_every_meeting_depth_gives_the_same_inertia(robot):
    # identity: M_ji is a power, the same in every frame between joints j and i, so the
    # classical CRBA (forces carried to j), every motion carried to the tip, and the
    # searched depths all give one M
    s, chain, algebra = _sx_chain(robot)
    q, n = algebra.q, s.nq
    candidates = {"classical": list(range(n)), "at the tip": [n - 1] * n, "searched": None}
    functions = {name: ca.Function("M", [q], [crba.inertia_matrix(chain, algebra, depths=depths)])
                 for name, depths in candidates.items()}
    rng = np.random.default_rng(13)
    for _ in range(5):
        point = rng.uniform(-np.pi, np.pi, n)
        expected = np.asarray(functions["classical"](point))
        for name in ("at the tip", "searched"):
            got = np.asarray(functions[name](point))
            assert np.abs(got - expected).max() <= EXACT_TOLERANCE * np.abs(expected).max(), name


def test_a_lower_meeting_frame_is_exact_in_sympy():
    chain = chain_from_spec(arm_spec("double_pendulum"))
    algebra = SympyAlgebra(chain.nq)
    difference = crba.inertia_matrix(chain, algebra, depths=[1, 1]) - crba.inertia_matrix(chain, algebra)
    assert sp.simplify(difference) == sp.zeros(chain.nq, chain.nq)


def test_the_search_never_grows_m_and_shrinks_the_ur5s():
    s, chain, algebra = _sx_chain("ur5")
    classical = algebra.instructions(crba.inertia_matrix(chain, algebra, depths=list(range(s.nq))))
    searched = algebra.instructions(crba.inertia_matrix(chain, algebra))
    assert searched < classical


def test_meeting_depths_finds_the_minimum_of_a_separable_size():
    # each joint's depth costs alone: coordinate descent reaches the true minimum
    cost = [[5, 3, 4], [0, 2, 1], [0, 0, 7]]  # cost[j][depth]
    depths = crba.meeting_depths([0, 1, 2], lambda d: sum(cost[j][d[j]] for j in range(3)))
    assert depths == [1, 2, 2]


def test_meeting_depths_keeps_the_start_when_nothing_is_smaller():
    assert crba.meeting_depths([0, 1, 2], lambda d: 10 + sum(d)) == [0, 1, 2]


@pytest.mark.parametrize("axis", [sp.rot_axis1, sp.rot_axis2, sp.rot_axis3])
@pytest.mark.parametrize("sign", [1, -1])
def test_turned_in_plane_is_the_full_product(axis, sign):
    # rot_axisN(theta) turns the frame by theta, so it turns vectors by -theta
    theta = sp.Symbol("theta", real=True)
    entries = sp.symbols("Ixx Ixy Ixz Iyy Iyz Izz", real=True)
    inertia = sp.Matrix([[entries[0], entries[1], entries[2]], [entries[1], entries[3], entries[4]],
                         [entries[2], entries[4], entries[5]]])
    rotation = axis(-sign * theta)
    assert crba.rotation_plane(rotation) is not None
    difference = crba.turned_in_plane(SympyAlgebra, rotation, inertia) - rotation * inertia * rotation.T
    assert sp.simplify(difference) == sp.zeros(3, 3)


def test_rotation_plane_needs_a_coordinate_axis():
    theta = sp.Symbol("theta", real=True)
    tilted = sp.Matrix(sp.Quaternion.from_axis_angle((1, 1, 0), theta).to_rotation_matrix())
    assert crba.rotation_plane(tilted) is None
    assert crba.rotation_plane(ca.SX.sym("R", 3, 3)) is None
    assert crba.rotation_plane(sp.rot_axis3(theta).T) == (2, 0, 1)


def test_shift_is_the_product_of_skew_matrices():
    # the parallel-axis term written out equals -[p]x [r + m p]x - [r]x [p]x
    m = sp.Symbol("m", positive=True)
    p = sp.Matrix(sp.symbols("p0:3", real=True))
    r = sp.Matrix(sp.symbols("r0:3", real=True))
    skew = lambda v: crba.skew(SympyAlgebra, v)  # noqa: E731
    expected = -(skew(p) * skew(r + m * p)) - skew(r) * skew(p)
    for i in range(3):
        for j in range(3):
            assert sp.expand(crba._shift(m, p, r, i, j) - expected[i, j]) == 0


def test_motion_to_child_keeps_power():
    # the dual of force_to_parent: w . n + v . f is the same in parent and child frames
    rng = np.random.default_rng(14)
    rotation = sp.Matrix(sp.Quaternion.from_axis_angle(tuple(rng.normal(size=3)), 0.7).to_rotation_matrix()).evalf()
    offset = sp.Matrix(rng.normal(size=3))
    w, v, n, f = (sp.Matrix(rng.normal(size=3)) for _ in range(4))
    w_child, v_child = crba.motion_to_child(SympyAlgebra, (sp.eye(3), rotation, offset), w, v)
    n_parent, f_parent = newton_euler.force_to_parent(SympyAlgebra, rotation, offset, n, f)
    assert abs(float(w_child.dot(n) + v_child.dot(f) - (w.dot(n_parent) + v.dot(f_parent)))) < 1e-12
