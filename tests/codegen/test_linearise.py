"""The linearised closed loop (lin_A1, lin_A2, lin_F) against closed forms worked by hand."""

from __future__ import annotations

import numpy as np
import pytest
import reference_planar2 as book
from conftest import own_model_loop

# Closed forms versus an LDL^T solve of a well-conditioned 2x2 or 3x3: rounding only.
ROUNDING_TOLERANCE = 1e-9


@pytest.mark.parametrize("robot", ["planar2", "egeland3c", "egeland3"])
def test_exact_model_gives_the_nominal_decoupled_loop(robot):
    # hand: M_C = M, N_C = N  =>  A1 = M^-1 (-M Kp) = -Kp and A2 = -Kv at any state
    f, s = own_model_loop(robot)
    n = s.nq
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, dq, ddq = rng.uniform(-3, 3, n), rng.uniform(-2, 2, n), rng.uniform(-5, 5, n)
        kp, kv = rng.uniform(10, 200, n), rng.uniform(5, 30, n)
        A1, A2, F = (np.asarray(x) for x in f(q, dq, ddq, kp, kv, np.ones((n, n)), np.ones(n)))
        np.testing.assert_allclose(A1, -np.diag(kp), atol=ROUNDING_TOLERANCE * kp.max())
        np.testing.assert_allclose(A2, -np.diag(kv), atol=ROUNDING_TOLERANCE * kp.max())
        assert F[0, 1] == 1 and F[1, 0] == pytest.approx(-kp[0]) and F[1, 1] == pytest.approx(-kv[0])


def test_no_compensation_on_planar2_against_the_book_equations():
    # hand: n_C = 0 and dq = 0, ddq = 0: A1 = M^-1 (-dG/dq - M Kp), A2 = M^-1 (-dV/d(dq)) = 0
    f, _ = own_model_loop("planar2")
    rng = np.random.default_rng(6)
    kp, kv = np.array([100.0, 100.0]), np.array([20.0, 20.0])
    for _ in range(10):
        q = rng.uniform(-3, 3, 2)
        s1, s12 = np.sin(q[0]), np.sin(q[0] + q[1])
        g, m1, m2, a1, a2 = book.GRAVITY, book.M1, book.M2, book.A1, book.A2
        dG = np.array([[-(m1 + m2) * g * a1 * s1 - m2 * g * a2 * s12, -m2 * g * a2 * s12],
                       [-m2 * g * a2 * s12, -m2 * g * a2 * s12]])
        M = book.inertia_matrix(q)
        A1, A2, _ = (np.asarray(x) for x in f(q, np.zeros(2), np.zeros(2), kp, kv, np.ones((2, 2)), np.zeros(2)))
        np.testing.assert_allclose(A1, np.linalg.solve(M, -dG - M * kp[None, :]), atol=ROUNDING_TOLERANCE * 100)
        np.testing.assert_allclose(A2, -np.diag(kv), atol=ROUNDING_TOLERANCE * 100)


def test_no_compensation_velocity_terms_on_planar2():
    # hand: n_C = 0: A2 = M^-1 (-dV/d(dq) - M Kv) with V of the book's equation (1)
    f, _ = own_model_loop("planar2")
    q, dq = np.array([0.3, -0.7]), np.array([0.9, -1.3])
    h = -book.M2 * book.A1 * book.A2 * np.sin(q[1])
    dV = np.array([[2 * h * dq[1], 2 * h * (dq[0] + dq[1])], [-2 * h * dq[0], 0.0]])
    M = book.inertia_matrix(q)
    kv = np.array([20.0, 20.0])
    _, A2, _ = (np.asarray(x) for x in f(q, dq, np.zeros(2), np.full(2, 100.0), kv, np.ones((2, 2)), np.zeros(2)))
    np.testing.assert_allclose(A2, np.linalg.solve(M, -dV - M * kv[None, :]), atol=ROUNDING_TOLERANCE * 100)


def test_alpha_scales_the_first_block_only():
    # hand: M_C = diag(alpha, 1, 1) .* M with M block diagonal (M12 = M13 = 0 in eq 45):
    # M^-1 M_C = diag(alpha, 1, 1), so A1_11 = -alpha kp and nothing else changes
    f, _ = own_model_loop("egeland3")
    kp, kv = np.full(3, 100.0), np.full(3, 20.0)
    mc = np.ones((3, 3))
    mc[0, 0] = 0.7
    A1, A2, _ = (np.asarray(x) for x in f(np.radians([10, 60, -60]), np.zeros(3), np.zeros(3), kp, kv, mc, np.ones(3)))
    expected1, expected2 = -np.diag(kp), -np.diag(kv)
    expected1[0, 0], expected2[0, 0] = -70.0, -14.0
    np.testing.assert_allclose(A1, expected1, atol=ROUNDING_TOLERANCE * 100)
    np.testing.assert_allclose(A2, expected2, atol=ROUNDING_TOLERANCE * 100)


def test_controller_parameters_are_a_separate_input():
    # hand: planar2 with every mass doubled in the controller only: M_C = 2 M, N_C = 2 N;
    # at dq = 0, ddq = 0: A1 = M^-1 (dG/dq - 2 M Kp) ... = dG/dq-term + (-2 Kp)
    f, s = own_model_loop("planar2", symbolic=True)
    p = np.array([v for _, v in s.parameters])
    names = [k for k, _ in s.parameters]
    pc = p.copy()
    pc[names.index("m1")] *= 2
    pc[names.index("m2")] *= 2
    q = np.array([0.4, 0.9])
    kp, kv = np.full(2, 100.0), np.full(2, 20.0)
    A1, A2, _ = (np.asarray(x) for x in f(q, np.zeros(2), np.zeros(2), kp, kv, np.ones((2, 2)), np.ones(2), pc, p))
    s1, s12 = np.sin(q[0]), np.sin(q[0] + q[1])
    g = book.GRAVITY
    dG = np.array([[-2 * g * s1 - g * s12, -g * s12], [-g * s12, -g * s12]])  # unit masses and lengths
    M = book.inertia_matrix(q)
    np.testing.assert_allclose(A1, np.linalg.solve(M, 2 * dG - dG) - 2 * np.diag(kp), atol=1e-7)
    np.testing.assert_allclose(A2, -2 * np.diag(kv), atol=1e-7)
