"""Dynamics, Lagrange: Lagrange's equations of a chain, giving M, C, V, G, F and N.

The kinetic energy of link i is 1/2 m_i |v_ci|^2 + 1/2 w_i^T R_i I_i R_i^T w_i with
v_ci = J_vi dq and w_i = J_wi dq, so T = 1/2 dq^T M dq with

    M(q) = sum_i m_i J_vi^T J_vi + J_wi^T R_i I_i R_i^T J_wi  (+ diag(armature)).

Building M from geometric link Jacobians is the Lagrangian route without expanding T and
differentiating it twice, which keeps expressions small. The Euler-Lagrange equations
then give the Coriolis/centrifugal term through the Christoffel symbols of M,

    C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) dq_i,   V = C dq,

and gravity as the gradient of the potential P = -sum_i m_i g^T p_ci, computed as
G = -sum_i J_vi^T m_i g. Friction is F = Fv dq + Fc sign(dq), and

    M(q) qdd + N(q, dq) = tau,   N = V + F + G.

The same formulas run over sympy (exact, printable) or CasADi SX (no expansion, for real
arms): the arithmetic is a strategy object from :mod:`ctgen.dynamics.algebra`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import sympy as sp

from ctgen.dynamics.algebra import SympyAlgebra
from ctgen.dynamics.chain import Chain, joint_frames
from ctgen.dynamics.exact import with_decimals, with_fractions
from ctgen.spec.expressions import exact_bits

#: Largest expanded entry (sympy count_ops) that :func:`simplified` trigsimps. trigsimp's
#: time grows steeply with the size: entries of planar2 with a symbolic payload (at most
#: 640 operations) take 0.2-1 s each over fractions; an identified planar2 with a 50 kg
#: payload has entries of 1200 operations, 2-3 s each over fractions and 20-75 s each
#: over decimals.
TRIGSIMP_MAX_OPS = 700
#: ... in at most this many terms: trigsimp's time grows with the terms as much as with the
#: operations (planar2 with a symbolic payload: at most 53 terms; a mass of (m1 + m2)**64
#: expands into 68 terms of 600 operations, 3.8 s of trigsimp for one entry).
TRIGSIMP_MAX_TERMS = 60
#: Largest expansion, by :func:`expanded_terms`' upper bound (which ignores cancellations:
#: planar2's Christoffel entries count dozens and expand to a few), that :func:`simplified`
#: expands at all: expand of a few thousand terms takes well under a second; (m1 + m2 +
#: a1 + a2)**64 has 47905 and took 18 s, a longer sum minutes.
EXPAND_MAX_TERMS = 2000
#: ... and whose numbers, as fractions, have at most this many bits (numerator and
#: denominator): a decimal of 17 digits has about 110; 1e-300, a legal centre of mass, is
#: 1/10^300 (1000 bits), over which trigsimp ran for minutes.
TRIGSIMP_MAX_NUMBER_BITS = 256


@dataclass(frozen=True)
class Dynamics:
    """Symbolic rigid-body dynamics of an n-joint arm.

    Attributes
    ----------
    q, dq : sympy.Matrix, shape (n, 1)
        Joint positions (rad or m) and velocities.
    parameters : tuple of sympy.Symbol
        The spec's named parameters, in spec order, free in every expression below.
    M : sympy.Matrix, shape (n, n)
        Inertia matrix, symmetric positive definite.
    C : sympy.Matrix, shape (n, n)
        Coriolis matrix from Christoffel symbols; V = C dq and Mdot - 2C is skew.
    V, G, F, N : sympy.Matrix, shape (n, 1)
        Coriolis/centrifugal, gravity, friction and total nonlinear terms (N m or N).
    kinetic, potential : sympy.Expr
        T = 1/2 dq^T M dq (J) and P (J), with G = dP/dq; an explicit mass-matrix model's P
        is None where its gravity is too large to integrate
        (ctgen.dynamics.explicit.potential_from_gravity).
    """

    q: sp.Matrix
    dq: sp.Matrix
    parameters: tuple
    M: sp.Matrix
    C: sp.Matrix
    V: sp.Matrix
    G: sp.Matrix
    F: sp.Matrix
    N: sp.Matrix
    kinetic: sp.Expr
    potential: sp.Expr | None

    @property
    def nq(self) -> int:
        return self.q.shape[0]


@dataclass(frozen=True)
class LinkKinematics:
    """Where link i is: its frame's rotation, its centre of mass and its Jacobians."""

    rotation: object  # (3, 3), link frame in base frame
    com: object  # (3, 1), base frame (m)
    jacobian_linear: object  # (3, n), d(com)/d(dq)
    jacobian_angular: object  # (3, n), angular velocity / dq


def link_kinematics(chain: Chain, algebra) -> list[LinkKinematics]:
    """Forward kinematics and geometric Jacobians of every link's centre of mass."""
    n, c = chain.nq, algebra.constant
    frames = joint_frames(chain, algebra)
    out = []
    for i, link in enumerate(chain.links):
        frame = frames[i].link
        rotation = frame[:3, :3]
        com = rotation @ c(link.com) + frame[:3, 3]
        jv = algebra.zeros(3, n)
        jw = algebra.zeros(3, n)
        for j in range(i + 1):
            if chain.joints[j].kind == "revolute":
                jv[:, j] = algebra.cross(frames[j].axis, com - frames[j].origin)
                jw[:, j] = frames[j].axis
            else:
                jv[:, j] = frames[j].axis
        out.append(LinkKinematics(rotation, com, jv, jw))
    return out


def inertia_matrix(chain: Chain, links: list[LinkKinematics], algebra) -> object:
    """M(q) = sum_i m_i Jv^T Jv + Jw^T R I R^T Jw, plus the armature on the diagonal."""
    n, c = chain.nq, algebra.constant
    M = algebra.zeros(n, n)
    for link, kin in zip(chain.links, links):
        jv, jw = kin.jacobian_linear, kin.jacobian_angular
        if link.mass != 0:
            M += c(link.mass) * (jv.T @ jv)
        if link.inertia != sp.zeros(3, 3):
            M += jw.T @ (kin.rotation @ c(link.inertia) @ kin.rotation.T) @ jw
    for i, armature in enumerate(chain.armature):
        if armature != 0:
            M[i, i] += c(armature)
    return M


def coriolis_matrix(M, algebra) -> object:
    """C(q, dq) from the Christoffel symbols of the first kind of M."""
    n = M.shape[0]
    q, dq = algebra.q, algebra.dq
    dM = [algebra.diff(M, q[i]) for i in range(n)]  # dM[i][k, j] = dM_kj / dq_i
    C = algebra.zeros(n, n)
    for k in range(n):
        for j in range(n):
            C[k, j] = sum((dM[i][k, j] + dM[j][k, i] - dM[k][i, j]) * dq[i] for i in range(n)) / 2
    return C


def gravity_terms(chain: Chain, links: list[LinkKinematics], algebra) -> tuple:
    """G(q) = dP/dq = -sum_i Jv_i^T m_i g, and the potential P itself."""
    c = algebra.constant
    gravity = c(chain.gravity)
    G = algebra.zeros(chain.nq, 1)
    potential = 0
    for link, kin in zip(chain.links, links):
        if link.mass == 0:
            continue
        G -= c(link.mass) * (kin.jacobian_linear.T @ gravity)
        potential -= c(link.mass) * algebra.scalar(gravity.T @ kin.com)
    return G, potential


def friction_terms(chain: Chain, algebra) -> object:
    """F(dq) = Fv dq + Fc sign(dq), per joint."""
    c, dq = algebra.constant, algebra.dq
    F = algebra.zeros(chain.nq, 1)
    for i, (fv, fc) in enumerate(zip(chain.viscous, chain.coulomb)):
        if fv != 0:
            F[i] += c(fv) * dq[i]
        if fc != 0:
            F[i] += c(fc) * algebra.sign(dq[i])
    return F


def link_inertia(chain: Chain, algebra) -> tuple[list, object]:
    """The first step of :func:`lagrange`: every link's kinematics and M(q)."""
    links = link_kinematics(chain, algebra)
    return links, inertia_matrix(chain, links, algebra)


def lagrange(chain: Chain, parameters: tuple, algebra=None, first_step: tuple | None = None) -> Dynamics:
    """Derive the dynamics of ``chain`` by Lagrange's equations.

    Parameters
    ----------
    chain : Chain
        From :func:`ctgen.dynamics.chain.chain_from_spec`.
    parameters : tuple of sympy.Symbol
        The spec's parameter symbols, recorded in the result in spec order.
    algebra : SympyAlgebra or CasadiAlgebra, optional
        Where to compute; sympy (exact expressions) by default.
    first_step : (links, M), optional
        :func:`link_inertia` already computed in ``algebra`` (the derivation continues
        from it rather than computing it again).
    """
    algebra = algebra or SympyAlgebra(chain.nq)
    q, dq = algebra.q, algebra.dq
    links, M = first_step if first_step is not None else link_inertia(chain, algebra)
    C = coriolis_matrix(M, algebra)
    V = C @ dq
    G, potential = gravity_terms(chain, links, algebra)
    F = friction_terms(chain, algebra)
    kinetic = algebra.scalar(dq.T @ M @ dq) / 2
    return Dynamics(q, dq, tuple(parameters), M, C, V, G, F, V + F + G, kinetic, potential)


def simplified(dyn: Dynamics) -> Dynamics:
    """The same dynamics with every entry trigonometrically simplified, for display.

    Entry-wise ``trigsimp`` is affordable for small arms; code generation does not need
    it (common subexpressions are shared instead). Its work is bounded by the size of what
    it is given (:func:`bounded_trigsimp`), and decimals are simplified as fractions
    (:mod:`ctgen.dynamics.exact`).
    """

    def tidy(matrix: sp.Matrix) -> sp.Matrix:
        return matrix.applyfunc(lambda e: sp.factor_terms(bounded_trigsimp(e)))

    M, C, G, F = tidy(dyn.M), tidy(dyn.C), tidy(dyn.G), dyn.F
    V = tidy(dyn.V)
    return Dynamics(
        dyn.q, dyn.dq, dyn.parameters, M, C, V, G, F, V + F + G,
        bounded_trigsimp(dyn.kinetic), None if dyn.potential is None else bounded_trigsimp(dyn.potential),
    )


def expanded_terms(expr: sp.Expr) -> int:
    """An upper bound on the terms of ``expand(expr)``, counted without expanding: a sum
    adds its terms' counts, a product multiplies them, a power n of k terms has at most
    C(n + k - 1, k - 1); anything else (a symbol, sin q) is one term."""
    if expr.is_Add:
        return sum(expanded_terms(a) for a in expr.args)
    if expr.is_Mul:
        return math.prod(expanded_terms(a) for a in expr.args)
    if expr.is_Pow and expr.exp.is_Integer and expr.exp > 1:
        k = expanded_terms(expr.base)
        return math.comb(int(expr.exp) + k - 1, k - 1)
    return 1


def bounded_trigsimp(expr: sp.Expr) -> sp.Expr:
    """``trigsimp(expand(expr))`` when the expanded form has at most TRIGSIMP_MAX_OPS
    operations (sympy count_ops) in at most TRIGSIMP_MAX_TERMS terms, and its numbers, as
    fractions, at most TRIGSIMP_MAX_NUMBER_BITS bits each; else the expanded form as it is. An entry whose
    expansion could have more than EXPAND_MAX_TERMS terms (:func:`expanded_terms`, counted
    before expanding, which alone can take minutes) is returned as it is."""
    if expanded_terms(expr) > EXPAND_MAX_TERMS:
        return expr  # not even expanded: (m1 + m2 + a1 + a2)**64 has 47905 terms
    expanded = sp.expand(expr)
    if sp.count_ops(expanded) > TRIGSIMP_MAX_OPS or len(sp.Add.make_args(expanded)) > TRIGSIMP_MAX_TERMS:
        return expanded
    exact, decimals = with_fractions(expanded)
    if any(exact_bits(r) > TRIGSIMP_MAX_NUMBER_BITS for r in exact.atoms(sp.Rational)):
        return expanded
    out = sp.trigsimp(exact)
    return with_decimals(out) if decimals else out
