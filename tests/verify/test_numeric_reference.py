"""The numeric Newton-Euler reference itself, against the book and closed forms."""

from __future__ import annotations

import numpy as np
import reference_planar2 as book
from specs import ROTATING_SLIDER

from ctgen import spec
from ctgen.verify.numeric_reference import NewtonEuler


def test_planar2_newton_euler_equals_equation_1(planar2_spec):
    ne = NewtonEuler(planar2_spec)
    rng = np.random.default_rng(1)
    for _ in range(100):
        q, dq, a = rng.uniform(-3, 3, (3, 2))
        expected = book.inertia_matrix(q) @ a + book.nonlinear_terms(q, dq)
        np.testing.assert_allclose(ne.inverse_dynamics(q, dq, a), expected, rtol=1e-13, atol=1e-12)


def test_rotating_prismatic_closed_form():
    """A slider of mass m at radius r on an arm turning about vertical z (no gravity effect):
    tau_theta = (I + m r^2) thdd + 2 m r rdot thdot, f_r = m rdd - m r thdot^2."""
    robot = spec.parse(ROTATING_SLIDER, "rp.toml")
    ne = NewtonEuler(robot)
    m, inertia = 2.0, 0.15
    rng = np.random.default_rng(2)
    for _ in range(20):
        (th, r), (thd, rd), (thdd, rdd) = rng.uniform(-2, 2, (3, 2))
        tau = ne.inverse_dynamics([th, r], [thd, rd], [thdd, rdd])
        np.testing.assert_allclose(tau, [(inertia + m * r * r) * thdd + 2 * m * r * rd * thd,
                                         m * rdd - m * r * thd**2], rtol=1e-12, atol=1e-12)


def test_forward_dynamics_inverts_inverse_dynamics(planar2_spec):
    ne = NewtonEuler(planar2_spec)
    q, dq, a = np.array([0.3, 1.2]), np.array([-0.4, 0.8]), np.array([1.5, -2.0])
    np.testing.assert_allclose(ne.forward_dynamics(q, dq, ne.inverse_dynamics(q, dq, a)), a, rtol=1e-12)
