"""Stage 5, functions: the CasADi Function set that ctgen emits, one builder per quantity.

Every function is named ``<robot>_<quantity>`` and takes dense column vectors; with
symbolic parameters each takes the parameter vector ``p`` as its last input. The table
of ports (name, shape, meaning) travels with each function so that the header can
document it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from gen import derive, newton_euler
from gen.derive import Dynamics
from gen.lower import lower_matrices
from gen.spec import RobotSpec


@dataclass(frozen=True)
class Port:
    """One input or output: name, shape and a line saying what it is (with units)."""

    name: str
    rows: int
    cols: int
    doc: str


@dataclass(frozen=True)
class GeneratedFunction:
    """A CasADi Function with the documentation the header prints for it."""

    quantity: str
    function: ca.Function
    inputs: tuple
    outputs: tuple
    doc: str


@dataclass(frozen=True)
class SymbolicModel:
    """The lowered dynamics: SX inputs and the SX expressions of M, C, G and N.

    Attributes
    ----------
    robot : str
    q, dq : casadi.SX, shape (n, 1)
    p : casadi.SX or None
        The runtime parameter vector, or None when the numbers are compiled in.
    parameter_names : tuple of str
        Names of the entries of p, in order (empty when p is None).
    M, C : casadi.SX, shape (n, n)
        From the Lagrange derivation.
    G : casadi.SX, shape (n, 1)
    N : casadi.SX, shape (n, 1)
        By the chosen control law's formulation.
    inverse_dynamics : callable
        SX acceleration (n, 1) -> SX torque M a + N, by the chosen formulation.
    control_law : {"newton-euler", "lagrange"}
        How ``id``, ``ct_pd`` and ``N`` are built: recursive Newton-Euler, or M a + N
        from the Lagrange expressions (``auto`` resolves to one of them).
    """

    robot: str
    q: ca.SX
    dq: ca.SX
    p: ca.SX | None
    parameter_names: tuple
    M: ca.SX
    C: ca.SX
    G: ca.SX
    N: ca.SX
    inverse_dynamics: Callable
    control_law: str

    @property
    def nq(self) -> int:
        return self.q.shape[0]


#: Formulations of ``id``, ``ct_pd`` and ``N``. The default, ``auto``, takes the one whose
#: computed-torque law has fewer SX instructions, i.e. fewer operations in the C: the
#: simplified Lagrange closed form for small arms (planar2: 58 against 65), recursive
#: Newton-Euler, whose graph grows as O(n) rather than O(n^3), for real arms (Panda: 1145
#: against 23975). ``ctgen bench`` times both.
CONTROL_LAWS = ("newton-euler", "lagrange")
DEFAULT_CONTROL_LAW = "auto"


def _inputs(spec: RobotSpec, n: int, symbolic_parameters: bool):
    """SX inputs q, dq, p and each parameter's binding (an entry of p, or its number)."""
    q = ca.SX.sym("q", n)
    dq = ca.SX.sym("dq", n)
    names = tuple(name for name, _ in spec.parameters)
    if symbolic_parameters and names:
        p = ca.SX.sym("p", len(names))
        bindings = {spec.symbols[k]: p[i] for i, k in enumerate(names)}
    else:
        p, names = None, ()
        bindings = dict(spec.parameter_values)
    return q, dq, p, names, bindings


def _assemble(spec, chain, algebra, p, names, lagrange_terms, control_law: str) -> SymbolicModel:
    """Combine Lagrange's M, C, G, N with the chosen formulation of inverse dynamics."""
    M, C, G, N_lagrange = lagrange_terms
    if control_law == "auto":
        candidates = [_assemble(spec, chain, algebra, p, names, lagrange_terms, law) for law in CONTROL_LAWS]
        return min(candidates, key=lambda m: computed_torque_pd_function(m).function.n_instructions())
    if control_law not in CONTROL_LAWS:
        raise ValueError(f"unknown control law {control_law!r}")
    if control_law == "lagrange":
        def inverse(a):
            return ca.mtimes(M, a) + N_lagrange
    else:
        def inverse(a):
            return newton_euler.inverse_dynamics(chain, algebra, a)
    N = N_lagrange if control_law == "lagrange" else inverse(ca.SX.zeros(chain.nq, 1))
    return SymbolicModel(spec.name, algebra.q, algebra.dq, p, names, M, C, G, N, inverse, control_law)


def symbolic_model(dyn: Dynamics, chain, spec: RobotSpec, symbolic_parameters: bool,
                   control_law: str = DEFAULT_CONTROL_LAW) -> SymbolicModel:
    """Lower sympy dynamics ``dyn`` to SX with the parameters as an input ``p`` or as numbers.

    Parameters
    ----------
    dyn : Dynamics
        From :func:`gen.derive.lagrange` in sympy.
    chain : gen.model.Chain or None
        The chain ``dyn`` was derived from, for the Newton-Euler formulation; None for an
        explicit model, which then takes the Lagrange formulation only.
    spec : RobotSpec
        Supplies the robot name and the nominal parameter values.
    symbolic_parameters : bool
        Keep the parameters as the runtime input ``p`` instead of compiling them in.
    control_law : {"auto", "newton-euler", "lagrange"}
    """
    n = dyn.nq
    q, dq, p, names, bindings = _inputs(spec, n, symbolic_parameters)
    algebra = derive.CasadiAlgebra(q, dq, bindings)
    joint_bindings = dict(bindings)
    joint_bindings.update({dyn.q[i]: q[i] for i in range(n)})
    joint_bindings.update({dyn.dq[i]: dq[i] for i in range(n)})
    terms = lower_matrices([dyn.M, dyn.C, dyn.G, dyn.N], joint_bindings)
    return _assemble(spec, chain, algebra, p, names, terms, control_law)


def symbolic_model_sx(chain, spec: RobotSpec, symbolic_parameters: bool,
                      control_law: str = DEFAULT_CONTROL_LAW) -> SymbolicModel:
    """Derive the dynamics of ``chain`` by Lagrange's equations directly in CasADi SX.

    The same formulas as the sympy derivation (:func:`gen.derive.lagrange`), evaluated on
    SX graphs: nothing is expanded, so 7-joint arms derive in seconds. The emitted C is
    the same Christoffel matrix computed as 1/2 dV/d(dq) of the Newton-Euler V, which is
    exact and far smaller (:func:`gen.newton_euler.coriolis_matrix`).
    """
    q, dq, p, names, bindings = _inputs(spec, chain.nq, symbolic_parameters)
    algebra = derive.CasadiAlgebra(q, dq, bindings)
    dyn = derive.lagrange(chain, tuple(spec.symbols.values()), algebra)
    C = newton_euler.coriolis_matrix(chain, algebra)
    return _assemble(spec, chain, algebra, p, names, (dyn.M, C, dyn.G, dyn.N), control_law)


# -- building blocks ----------------------------------------------------------------


def ldl_solve(A: ca.SX, b: ca.SX) -> ca.SX:
    """Solve A x = b for a symmetric positive definite A by an unrolled LDL^T factorisation.

    Unrolled, the factorisation costs about n^3/6 multiply-adds and no square roots,
    and the generated code has no branches or pivoting (M is positive definite).
    """
    n = A.shape[0]
    L = [[None] * n for _ in range(n)]
    d = [None] * n
    for j in range(n):
        d[j] = A[j, j] - sum((L[j][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0))
        for i in range(j + 1, n):
            L[i][j] = (A[i, j] - sum((L[i][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0))) / d[j]
    y = [None] * n
    for i in range(n):
        y[i] = b[i] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = y[i] / d[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))
    return ca.vertcat(*x)


def _formulation(model: SymbolicModel) -> str:
    if model.control_law == "lagrange":
        return "M and N of the Lagrange derivation"
    return "recursive Newton-Euler with the acceleration replaced"


def _vector(name: str, n: int, doc: str) -> Port:
    return Port(name, n, 1, doc)


def _make(model: SymbolicModel, quantity: str, inputs: list, outputs: list, doc: str) -> GeneratedFunction:
    """Wrap SX expressions into a named Function; inputs are (Port, SX) pairs."""
    in_ports = [port for port, _ in inputs]
    in_sx = [sx for _, sx in inputs]
    if model.p is not None:
        in_ports.append(_vector("p", model.p.shape[0], "parameters, in the order listed above"))
        in_sx.append(model.p)
    out_ports = [port for port, _ in outputs]
    out_sx = ca.cse([ca.densify(sx) for _, sx in outputs])
    function = ca.Function(
        f"{model.robot}_{quantity}",
        in_sx,
        out_sx,
        [p.name for p in in_ports],
        [p.name for p in out_ports],
    )
    return GeneratedFunction(quantity, function, tuple(in_ports), tuple(out_ports), doc)


def _q(n):
    return _vector("q", n, "joint positions (rad or m)")


def _dq(n):
    return _vector("dq", n, "joint velocities (rad/s or m/s)")


# -- one builder per emitted quantity --------------------------------------------------


def inertia_matrix_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    return _make(model, "M", [(_q(n), model.q)],
                 [(Port("M", n, n, "inertia matrix, symmetric positive definite (kg m^2)"), model.M)],
                 "Inertia matrix M(q).")


def nonlinear_terms_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    return _make(model, "N", [(_q(n), model.q), (_dq(n), model.dq)],
                 [(_vector("N", n, "N = V + F + G: Coriolis/centrifugal, friction, gravity (N m or N)"), model.N)],
                 "Nonlinear term N(q, dq) of M(q) qdd + N(q, dq) = tau.")


def gravity_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    return _make(model, "G", [(_q(n), model.q)],
                 [(_vector("G", n, "gravity torques (N m or N)"), model.G)],
                 "Gravity term G(q).")


def coriolis_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    return _make(model, "C", [(_q(n), model.q), (_dq(n), model.dq)],
                 [(Port("C", n, n, "Coriolis matrix from Christoffel symbols: V = C dq, Mdot - 2C skew"), model.C)],
                 "Coriolis/centrifugal matrix C(q, dq).")


def forward_dynamics_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    tau = ca.SX.sym("tau", n)
    qdd = ldl_solve(model.M, tau - model.N)
    return _make(model, "fd", [(_q(n), model.q), (_dq(n), model.dq),
                               (_vector("tau", n, "joint torques or forces (N m or N)"), tau)],
                 [(_vector("qdd", n, "joint accelerations (rad/s^2 or m/s^2)"), qdd)],
                 "Forward dynamics: qdd = M(q)^-1 (tau - N(q, dq)), by an unrolled LDL^T solve.")


def inverse_dynamics_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    qdd = ca.SX.sym("qdd", n)
    return _make(model, "id", [(_q(n), model.q), (_dq(n), model.dq),
                               (_vector("qdd", n, "joint accelerations (rad/s^2 or m/s^2)"), qdd)],
                 [(_vector("tau", n, "joint torques or forces (N m or N)"), model.inverse_dynamics(qdd))],
                 f"Inverse dynamics: tau = M(q) qdd + N(q, dq), by {_formulation(model)}.")


def nonlinear_jacobian_functions(model: SymbolicModel) -> list[GeneratedFunction]:
    n = model.nq
    ports = [(_q(n), model.q), (_dq(n), model.dq)]
    return [
        _make(model, "dN_dq", ports,
              [(Port("dN_dq", n, n, "Jacobian dN/dq, entry (i, j) = dN_i/dq_j"), ca.jacobian(model.N, model.q))],
              "Jacobian of N with respect to q (CasADi AD of the lowered N)."),
        _make(model, "dN_ddq", ports,
              [(Port("dN_ddq", n, n, "Jacobian dN/d(dq), entry (i, j) = dN_i/d(dq_j)"), ca.jacobian(model.N, model.dq))],
              "Jacobian of N with respect to dq (CasADi AD of the lowered N)."),
    ]


def computed_torque_pd_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    qr, dqr, ddqr = ca.SX.sym("qr", n), ca.SX.sym("dqr", n), ca.SX.sym("ddqr", n)
    kp, kv = ca.SX.sym("kp", n), ca.SX.sym("kv", n)
    u = ddqr + kv * (dqr - model.dq) + kp * (qr - model.q)
    tau = model.inverse_dynamics(u)
    return _make(model, "ct_pd", [
        (_q(n), model.q), (_dq(n), model.dq),
        (_vector("qr", n, "reference positions"), qr),
        (_vector("dqr", n, "reference velocities"), dqr),
        (_vector("ddqr", n, "reference accelerations"), ddqr),
        (_vector("kp", n, "diagonal of Kp (1/s^2)"), kp),
        (_vector("kv", n, "diagonal of Kv (1/s)"), kv),
    ], [(_vector("tau", n, "joint torques or forces (N m or N)"), tau)],
        "PD computed torque (Lewis et al. eq. 3.4-14): "
        f"tau = M(q) (ddqr + Kv (dqr - dq) + Kp (qr - q)) + N(q, dq), by {_formulation(model)}.")


def function_set(model: SymbolicModel) -> list[GeneratedFunction]:
    """Every function ctgen emits for one robot, in header order."""
    from gen.controllers import controller_functions  # it builds on this module

    return [
        inertia_matrix_function(model),
        nonlinear_terms_function(model),
        gravity_function(model),
        coriolis_function(model),
        forward_dynamics_function(model),
        inverse_dynamics_function(model),
        *nonlinear_jacobian_functions(model),
        computed_torque_pd_function(model),
        *controller_functions(model),
    ]
