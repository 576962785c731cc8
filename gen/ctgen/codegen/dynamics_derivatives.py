"""Codegen, dynamics derivatives: the partial derivatives of inverse and forward dynamics,
Pinocchio's ``computeRNEADerivatives`` and ``computeABADerivatives`` as generated C.

    <r>_id_derivatives(q, dq, ddq) -> dtau_dq, dtau_ddq, M
    <r>_fd_derivatives(q, dq, tau) -> dddq_dq, dddq_ddq, Minv

(dense, column-major, entry (i, j) the derivative of output i in input j; dtau/d(ddq) = M
and dddq/dtau = M^-1, so those are returned rather than recomputed, as Pinocchio does).

Each is derived in every form below and the one with fewer SX instructions (operations in
the C) is emitted, as ``fd`` chooses between LDL^T and ABA:

id, by CasADi's algorithmic differentiation of the lowered inverse dynamics (the RNEA or
the Lagrange closed form, whichever the model uses):
    ``forward``: ca.jacobian, n forward sweeps per input block;
    ``reverse``: n adjoint sweeps, one per torque, giving both blocks at once;
and, for a chain's Newton-Euler model without model-error scales, analytically:
    ``analytical``: Carpentier and Mansard's (RSS 2018) recursions of Pinocchio's
    computeRNEADerivatives, each quantity in its joint's frame
    (:mod:`ctgen.dynamics.rnea_derivatives`), on the parameters id runs on.
SX instructions with M, after CSE (analytical / reverse / forward): Panda 3568 / 6907 /
8384, UR5 1656 / 2015 / 2401, puma560 1786 / 2438 / 2682; planar2, whose auto formulation
is Lagrange's, has only the AD forms (64 / 65; its Newton-Euler model ties at 65).

fd, from the identity M(q) ddq + N(q, dq) = tau differentiated at ddq = fd(q, dq, tau):
    ``identity``: dddq/dx = -M^-1 dtau/dx evaluated at that ddq, the id derivatives above
    and one M^-1 by the unrolled LDL^T (Carpentier and Mansard 2018, eq. (11));
    ``forward``: ca.jacobian of the emitted fd itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ctgen.codegen.functions import ldl_solve
from ctgen.codegen.ports import (
    GeneratedFunction,
    Port,
    dq_port,
    make_function,
    q_port,
    smallest,
    tau_port,
    vector,
    with_parameters,
)
from ctgen.dynamics.rnea_derivatives import rnea_derivatives
from ctgen.dynamics.symbolic import SymbolicModel


def ddq_port(n: int) -> Port:
    return vector("ddq", n, "joint accelerations (rad/s^2 or m/s^2)")


def reverse_jacobian(f: ca.SX, x: ca.SX) -> ca.SX:
    """df/dx (rows f, columns x) by one adjoint sweep per entry of ``f``."""
    return ca.jtimes(f, x, ca.SX.eye(f.shape[0]), True).T


def id_partials_candidates(model: SymbolicModel, ddq: ca.SX) -> dict:
    """dtau/dq and dtau/d(dq) of tau = id(q, dq, ddq), shape (n, n) each, in each form:
    name -> (dtau_dq, dtau_ddq). The analytical form only for a chain's Newton-Euler model
    without model-error scales (whose id is M a + N, which the recursion would bypass), on
    the parameters its id runs on (the regrouped ones where the numbers are compiled in)."""
    n = model.nq
    tau = model.inverse_dynamics(ddq)
    both = reverse_jacobian(tau, ca.vertcat(model.q, model.dq))
    forms = {
        "reverse": (both[:, :n], both[:, n:]),
        "forward": (ca.jacobian(tau, model.q), ca.jacobian(tau, model.dq)),
    }
    if model.formulation == "newton-euler" and not model.scaled and model.chain is not None:
        forms["analytical"] = rnea_derivatives(model.chain, model.algebra, model.q, model.dq, ddq, model.standard)
    return forms


#: How each form is described in the header.
_ID_TEXT = {
    "analytical": "the analytical derivatives of the recursive Newton-Euler algorithm (Carpentier and Mansard, "
                  "RSS 2018), in joint frames",
    "reverse": "CasADi reverse-mode AD of the lowered inverse dynamics (one adjoint sweep per torque)",
    "forward": "CasADi forward-mode AD of the lowered inverse dynamics",
}
_FD_TEXT = {
    **{f"identity-{name}": "dddq/dx = -M^-1 dtau/dx at ddq = fd(q, dq, tau) (M ddq + N = tau differentiated), "
                           f"dtau/dx by {text} and M^-1 by an unrolled LDL^T" for name, text in _ID_TEXT.items()},
    "forward": "CasADi forward-mode AD of fd",
}


@dataclass(frozen=True)
class IdPartials:
    """The forms of :func:`id_partials_candidates` at a symbolic acceleration, built once
    and shared by id_derivatives and fd_derivatives' identity forms (which substitute
    ddq = fd(q, dq, tau)).

    Attributes
    ----------
    ddq : casadi.SX, shape (n, 1)
    forms : dict
        name -> (dtau_dq, dtau_ddq), shape (n, n) each.
    """

    ddq: ca.SX
    forms: dict


def id_partials(model: SymbolicModel) -> IdPartials:
    ddq = ca.SX.sym("ddq", model.nq)
    return IdPartials(ddq, id_partials_candidates(model, ddq))


def id_derivatives_forms(model: SymbolicModel, partials: IdPartials) -> dict:
    """``<r>_id_derivatives`` in each form of ``partials``: name -> GeneratedFunction."""
    n = model.nq
    inputs = [(q_port(n), model.q), (dq_port(n), model.dq), (ddq_port(n), partials.ddq)]
    built = {}
    for name, (dq_part, ddq_part) in partials.forms.items():
        outputs = [
            (Port("dtau_dq", n, n, "dtau/dq, entry (i, j) = dtau_i/dq_j (N m/rad)"), dq_part),
            (Port("dtau_ddq", n, n, "dtau/d(dq), entry (i, j) = dtau_i/d(dq_j) (N m s/rad)"), ddq_part),
            (Port("M", n, n, "dtau/d(ddq) = M(q), the inertia matrix (kg m^2)"), model.M),
        ]
        built[name] = make_function(model, "id_derivatives", inputs, outputs,
                                    "Partial derivatives of inverse dynamics tau = M(q) ddq + N(q, dq) "
                                    f"(Pinocchio's computeRNEADerivatives), by {_ID_TEXT[name]}.")
    return built


def id_derivatives_function(model: SymbolicModel, partials: IdPartials) -> GeneratedFunction:
    """``<r>_id_derivatives(q, dq, ddq) -> dtau_dq, dtau_ddq, M`` in its smallest form."""
    return smallest(id_derivatives_forms(model, partials))


def fd_partials_candidates(model: SymbolicModel, fd: ca.Function, tau: ca.SX, partials: IdPartials) -> dict:
    """dddq/dq, dddq/d(dq) and M^-1 of ddq = fd(q, dq, tau) in each form: name ->
    (dddq_dq, dddq_ddq, Minv); the identity once with each form of the id partials."""
    n = model.nq
    ddq = with_parameters(model, fd)(model.q, model.dq, tau)
    minv = ldl_solve(model.M, ca.SX.eye(n))
    forms = {}
    for name, parts in partials.forms.items():
        dq_part, ddq_part = ca.substitute(list(parts), [partials.ddq], [ddq])
        forms[f"identity-{name}"] = (-minv @ dq_part, -minv @ ddq_part, minv)
    forms["forward"] = (ca.jacobian(ddq, model.q), ca.jacobian(ddq, model.dq), minv)
    return forms


def fd_derivatives_forms(model: SymbolicModel, fd: GeneratedFunction, partials: IdPartials) -> dict:
    """``<r>_fd_derivatives`` in each form of :func:`fd_partials_candidates`: name ->
    GeneratedFunction; ``fd`` is the emitted forward dynamics (its graph is reused)."""
    n = model.nq
    tau = ca.SX.sym("tau", n)
    inputs = [(q_port(n), model.q), (dq_port(n), model.dq), (tau_port(n), tau)]
    built = {}
    for name, (dq_part, ddq_part, minv) in fd_partials_candidates(model, fd.function, tau, partials).items():
        outputs = [
            (Port("dddq_dq", n, n, "d(ddq)/dq, entry (i, j) = d(ddq_i)/dq_j (1/s^2)"), dq_part),
            (Port("dddq_ddq", n, n, "d(ddq)/d(dq), entry (i, j) = d(ddq_i)/d(dq_j) (1/s)"), ddq_part),
            (Port("Minv", n, n, "d(ddq)/dtau = M(q)^-1 (1/(kg m^2))"), minv),
        ]
        built[name] = make_function(model, "fd_derivatives", inputs, outputs,
                                    "Partial derivatives of forward dynamics ddq = M(q)^-1 (tau - N(q, dq)) "
                                    f"(Pinocchio's computeABADerivatives), by {_FD_TEXT[name]}.")
    return built


def fd_derivatives_function(model: SymbolicModel, fd: GeneratedFunction, partials: IdPartials) -> GeneratedFunction:
    """``<r>_fd_derivatives(q, dq, tau) -> dddq_dq, dddq_ddq, Minv`` in its smallest form."""
    return smallest(fd_derivatives_forms(model, fd, partials))
