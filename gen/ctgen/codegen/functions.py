"""Codegen, functions: the dynamics quantities ctgen emits, one builder per quantity.

M, N, G, C, fd, id and the Jacobians of N, each a :class:`~ctgen.codegen.ports.GeneratedFunction`
built from a :class:`~ctgen.dynamics.symbolic.SymbolicModel`. The control laws are in
:mod:`ctgen.codegen.laws`, the linearised closed loop in :mod:`ctgen.codegen.linearise`;
:func:`ctgen.codegen.pipeline.function_set` lists them all in header order.
"""

from __future__ import annotations

import casadi as ca

from ctgen.codegen.ports import (
    GeneratedFunction,
    Port,
    dq_port,
    make_function,
    q_port,
    smallest,
    tau_port,
    vector,
)
from ctgen.dynamics import aba
from ctgen.dynamics.symbolic import SymbolicModel


def ldl_solve(A: ca.SX, b: ca.SX) -> ca.SX:
    """Solve A X = B for a symmetric positive definite A by an unrolled LDL^T factorisation.

    Unrolled, the factorisation costs about n^3/6 multiply-adds and no square roots,
    and the generated code has no branches or pivoting (M is positive definite). B may
    have several columns; A is factorised once for all of them.
    """
    n = A.shape[0]
    L = [[None] * n for _ in range(n)]
    d = [None] * n
    for j in range(n):
        d[j] = A[j, j] - sum((L[j][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0))
        for i in range(j + 1, n):
            L[i][j] = (A[i, j] - sum((L[i][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0))) / d[j]
    columns = []
    for c in range(b.shape[1]):
        y = [None] * n
        for i in range(n):
            y[i] = b[i, c] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))
        x = [None] * n
        for i in reversed(range(n)):
            x[i] = y[i] / d[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))
        columns.append(ca.vertcat(*x))
    return ca.horzcat(*columns)


def formulation_text(model: SymbolicModel) -> str:
    """How id, ct_pd and N are computed, for the header."""
    if model.scaled:
        return "(mc .* M) qdd + nc .* N with the model-error scales of p"
    if model.formulation == "lagrange":
        return "M and N of the Lagrange derivation"
    return "recursive Newton-Euler with the acceleration replaced"


#: How M was built, for the header.
_INERTIA_TEXT = {
    "crba": "by the composite-rigid-body algorithm.",
    "lagrange": "from the Lagrange derivation.",
}


# -- one builder per emitted quantity --------------------------------------------------


def inertia_matrix_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    return make_function(model, "M", [(q_port(n), model.q)],
                         [(Port("M", n, n, "inertia matrix, symmetric positive definite (kg m^2)"), model.M)],
                         "Inertia matrix M(q), " + _INERTIA_TEXT[model.inertia_method])


def nonlinear_terms_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    return make_function(model, "N", [(q_port(n), model.q), (dq_port(n), model.dq)],
                         [(vector("N", n, "N = V + F + G: Coriolis/centrifugal, friction, gravity (N m or N)"), model.N)],
                         "Nonlinear term N(q, dq) of M(q) qdd + N(q, dq) = tau.")


def gravity_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    return make_function(model, "G", [(q_port(n), model.q)],
                         [(vector("G", n, "gravity torques (N m or N)"), model.G)],
                         "Gravity term G(q).")


def coriolis_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    return make_function(model, "C", [(q_port(n), model.q), (dq_port(n), model.dq)],
                         [(Port("C", n, n, "Coriolis matrix from Christoffel symbols: V = C dq, Mdot - 2C skew"), model.C)],
                         "Coriolis/centrifugal matrix C(q, dq).")


def forward_dynamics_candidates(model: SymbolicModel, tau: ca.SX) -> dict:
    """The forms of qdd = M^-1 (tau - N) for ``model``: the LDL^T solve with its M and N
    and, for the Newton-Euler formulation without model-error scales (which the recursion
    would bypass), the articulated-body algorithm (:mod:`ctgen.dynamics.aba`); name -> SX,
    shape (n, 1)."""
    forms = {"ldl": ldl_solve(model.M, tau - model.N)}
    if model.formulation == "newton-euler" and not model.scaled:
        forms["aba"] = aba.forward_dynamics(model.chain, model.algebra, tau)
    return forms


#: How each form of fd is described in the header.
_FORWARD_TEXT = {
    "ldl": "qdd = M(q)^-1 (tau - N(q, dq)), by an unrolled LDL^T solve.",
    "aba": "qdd = M(q)^-1 (tau - N(q, dq)), by the articulated-body algorithm.",
}


def forward_dynamics_function(model: SymbolicModel) -> GeneratedFunction:
    """fd in whichever form of :func:`forward_dynamics_candidates` has fewer SX
    instructions (the LDL^T solve for every arm ctgen ships; ``ctgen bench`` prints both)."""
    n = model.nq
    tau = ca.SX.sym("tau", n)
    inputs = [(q_port(n), model.q), (dq_port(n), model.dq), (tau_port(n), tau)]
    built = {name: make_function(model, "fd", inputs,
                                 [(vector("qdd", n, "joint accelerations (rad/s^2 or m/s^2)"), qdd)],
                                 "Forward dynamics: " + _FORWARD_TEXT[name])
             for name, qdd in forward_dynamics_candidates(model, tau).items()}
    return smallest(built)


def inverse_dynamics_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    qdd = ca.SX.sym("qdd", n)
    return make_function(model, "id", [(q_port(n), model.q), (dq_port(n), model.dq),
                                       (vector("qdd", n, "joint accelerations (rad/s^2 or m/s^2)"), qdd)],
                         [(tau_port(n), model.inverse_dynamics(qdd))],
                         f"Inverse dynamics: tau = M(q) qdd + N(q, dq), by {formulation_text(model)}.")


def nonlinear_jacobian_functions(model: SymbolicModel) -> list[GeneratedFunction]:
    n = model.nq
    ports = [(q_port(n), model.q), (dq_port(n), model.dq)]
    return [
        make_function(model, "dN_dq", ports,
                      [(Port("dN_dq", n, n, "Jacobian dN/dq, entry (i, j) = dN_i/dq_j"), ca.jacobian(model.N, model.q))],
                      "Jacobian of N with respect to q (CasADi AD of the lowered N)."),
        make_function(model, "dN_ddq", ports,
                      [(Port("dN_ddq", n, n, "Jacobian dN/d(dq), entry (i, j) = dN_i/d(dq_j)"), ca.jacobian(model.N, model.dq))],
                      "Jacobian of N with respect to dq (CasADi AD of the lowered N)."),
    ]
