"""Dynamics, explicit: an explicit-dynamics spec's model as the Dynamics a chain gives.

See :mod:`ctgen.spec.explicit` for the two forms. A mass-matrix model is taken as
written, even when it is physically inconsistent (``ctgen audit`` says where): G is
N(q, 0), the velocity terms are N(q, dq) - N(q, 0) (friction included there), and C is
the Christoffel matrix of the given M, which reproduces those velocity terms only when the
model is consistent. A Lagrangian gives M = d^2 T / d dq^2, C from M and G = dV/dq.
"""

from __future__ import annotations

import sympy as sp

from ctgen.dynamics.algebra import SympyAlgebra
from ctgen.dynamics.lagrange import Dynamics, coriolis_matrix, expanded_terms
from ctgen.spec.explicit import ExplicitDynamics

#: sympy's integrate of a power of a sine or cosine takes time that grows steeply with the
#: power (cos(x + y)^8 1 s, ^12 6 s, ^16 20 s here): :func:`potential_from_gravity` integrates
#: sums of at most POTENTIAL_MAX_TERMS terms, each with sines and cosines of total power at
#: most POTENTIAL_MAX_TRIG_POWER, and gives no potential beyond (counted, not timed).
POTENTIAL_MAX_TERMS = 200
POTENTIAL_MAX_TRIG_POWER = 6


def trig_power(term: sp.Expr) -> int:
    """The total power of the functions (sin, cos, ...) in one product: cos(q2)**3 sin(q3) is 4."""
    power = 0
    for factor in sp.Mul.make_args(term):
        base, exponent = factor.as_base_exp()
        if isinstance(base, sp.Function):
            power += int(exponent) if exponent.is_Integer else POTENTIAL_MAX_TRIG_POWER + 1
    return power


def _cheaply_integrable(expr: sp.Expr) -> bool:
    """Whether :func:`potential_from_gravity` may integrate ``expr`` (the bounds above),
    decided before expanding it."""
    if expanded_terms(expr) > POTENTIAL_MAX_TERMS:
        return False
    return all(trig_power(t) <= POTENTIAL_MAX_TRIG_POWER for t in sp.Add.make_args(sp.expand(expr)))


def potential_from_gravity(G: sp.Matrix, q: sp.Matrix) -> sp.Expr | None:
    """A potential P with dP/dq = G when G is a gradient, built from the tip inwards.

    P starts as the antiderivative of G_n in q_n; for k = n-1 .. 1 the part of
    G_k - dP/dq_k that does not depend on q_{k+1..n} is integrated in q_k and added.
    For a gradient field this returns its potential (up to a constant). For a field that
    is not one it returns the potential that keeps the distal joints' terms, which are
    the simplest (joint n carries the weight of the last link only) and hence the least
    likely to be misprinted; :mod:`ctgen.verify.audit` reports where grad P and G differ.

    Parameters
    ----------
    G : sympy.Matrix, shape (n, 1)
        Gravity torques, convention M qdd + ... + G = tau (N m).
    q : sympy.Matrix, shape (n, 1)

    Returns
    -------
    sympy.Expr or None
        None when an integrand is beyond POTENTIAL_MAX_TERMS or POTENTIAL_MAX_TRIG_POWER
        (``(M3 + cos(q2 + q3))**64`` in a gravity row ran for minutes).
    """
    n = q.shape[0]
    if not _cheaply_integrable(G[n - 1]):
        return None
    P = sp.integrate(sp.expand(G[n - 1]), q[n - 1])
    for k in reversed(range(n - 1)):
        residual = sp.expand(G[k] - P.diff(q[k]))
        later = set(q[k + 1:])
        kept = sum((t for t in sp.Add.make_args(residual) if not (t.free_symbols & later)), sp.Integer(0))
        if not _cheaply_integrable(kept):
            return None
        P += sp.integrate(kept, q[k])
    return P


def dynamics(model: ExplicitDynamics, parameters: tuple) -> Dynamics:
    """The :class:`Dynamics` of an explicit model (see the module docstring).

    Parameters
    ----------
    model : ExplicitDynamics
    parameters : tuple of sympy.Symbol
        The spec's parameter symbols, in spec order.
    """
    q, dq = model.q, model.dq
    zero_velocity = {v: 0 for v in dq}
    if model.form == "lagrangian":
        M = sp.hessian(model.kinetic, list(dq)).applyfunc(sp.expand)
        C = coriolis_matrix(M, SympyAlgebra(len(q), (q, dq)))
        V = C * dq
        G = sp.Matrix([model.potential.diff(v) for v in q])
        F = sp.zeros(len(q), 1)
        return Dynamics(q, dq, tuple(parameters), M, C, V, G, F, V + F + G, model.kinetic, model.potential)
    M = model.M
    N = model.N
    G = N.subs(zero_velocity)
    V = (N - G).applyfunc(sp.expand)
    C = coriolis_matrix(M, SympyAlgebra(len(q), (q, dq)))
    F = sp.zeros(len(q), 1)
    kinetic = (dq.T * M * dq)[0, 0] / 2
    return Dynamics(q, dq, tuple(parameters), M, C, V, G, F, N, kinetic, potential_from_gravity(G, q))
