"""Codegen, linearise: the linearised closed loop of Egeland (1986), eqs (13)-(22).

The plant is M(q) qdd + N(q, dq) = tau (ctgen's sign; Egeland's n is -N) and the
controller is computed torque with its own model (M_C, N_C):

    tau = M_C(q) (ddq_r + Kv (dq_r - dq) + Kp (q_r - q)) + N_C(q, dq).

The controller's model is the robot's own, with model error in three forms that the
generated C takes as inputs: an elementwise scale of M_C (``mc_scale``, n x n: the
paper's alpha and beta, or 0 to drop an entry), a per-row scale of N_C (``nc_scale``:
0 is no compensation, Delta n = n) and, with ``--symbolic-params``, the controller's own
parameter vector ``pc`` (scaled masses, say) beside the plant's ``p``:

    M_C = mc_scale .* M(q; pc),  N_C = nc_scale .* N(q, dq; pc).

Linearising the tracking-error dynamics about the reference (q, dq, ddq) gives, with the
paper's G1 = -Kp, G2 = -Kv and Delta n = n - n_C = N_C - N,

    A1 = M^-1 (d(Delta n)/dq + d(M_C a)/dq - d(M a)/dq + M_C G1),   a = ddq held,
    A2 = M^-1 (d(Delta n)/d(dq) + M_C G2),

which are the paper's eqs (17) and (18) at ddq = 0 (the paper's operating points). The
acceleration terms are the linearisation of M^-1 M_C ddq_r and M^-1 M ddq about a moving
reference; like the paper we leave out the term (dM^-1/dq) r0 driven by the residual
r0 = Delta n + (M_C - M) ddq, which vanishes when the model is exact. F is the 2n x 2n
system matrix in the paper's state ordering [q1, dq1, q2, dq2, ...] (eqs 19-22):
F_ii = [[0, 1], [(A1)_ii, (A2)_ii]], F_ij = [[0, 0], [(A1)_ij, (A2)_ij]].
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ctgen.codegen import emit
from ctgen.codegen.functions import ldl_solve
from ctgen.codegen.ports import (
    GeneratedFunction,
    Port,
    dq_port,
    make_function,
    q_port,
    vector,
)
from ctgen.dynamics.symbolic import SymbolicModel


@dataclass(frozen=True)
class ClosedLoop:
    """SX inputs and expressions of one linearised closed loop.

    Attributes
    ----------
    inputs : list of (Port, casadi.SX)
        q, dq, ddq, kp, kv, mc_scale, nc_scale and, with symbolic parameters, pc; the
        plant's p is appended by the function builder.
    A1, A2 : casadi.SX, shape (n, n)
        d(qdd)/dq and d(qdd)/d(dq) of the closed loop (1/s^2, 1/s).
    F : casadi.SX, shape (2n, 2n)
    """

    inputs: list
    A1: ca.SX
    A2: ca.SX
    F: ca.SX


def solve_columns(M: ca.SX, B: ca.SX) -> ca.SX:
    """M^-1 B for a symmetric positive definite M, column by column (unrolled LDL^T)."""
    return ca.horzcat(*[ldl_solve(M, B[:, j]) for j in range(B.shape[1])])


def system_matrix(A1: ca.SX, A2: ca.SX) -> ca.SX:
    """F of eqs (19)-(22) in the state ordering [q1, dq1, ..., qn, dqn]."""
    n = A1.shape[0]
    F = ca.SX.zeros(2 * n, 2 * n)
    for i in range(n):
        F[2 * i, 2 * i + 1] = 1
        for j in range(n):
            F[2 * i + 1, 2 * j] = A1[i, j]
            F[2 * i + 1, 2 * j + 1] = A2[i, j]
    return F


def closed_loop(model: SymbolicModel, M_C: ca.SX, N_C: ca.SX, extra_inputs: list) -> ClosedLoop:
    """A1, A2 and F for a controller model (M_C, N_C) given as SX in model.q, model.dq.

    Parameters
    ----------
    model : SymbolicModel
        The plant.
    M_C : casadi.SX, shape (n, n)
    N_C : casadi.SX, shape (n, 1)
        The controller's inertia matrix and nonlinear term (ctgen's sign).
    extra_inputs : list of (Port, casadi.SX)
        The inputs M_C and N_C depend on besides q and dq (scales, pc).
    """
    n = model.nq
    q, dq = model.q, model.dq
    ddq = ca.SX.sym("ddq", n)
    kp, kv = ca.SX.sym("kp", n), ca.SX.sym("kv", n)
    delta_n = N_C - model.N
    stiffness = (ca.jacobian(delta_n, q) + ca.jacobian(ca.mtimes(M_C, ddq), q)
                 - ca.jacobian(ca.mtimes(model.M, ddq), q) - ca.mtimes(M_C, ca.diag(kp)))
    damping = ca.jacobian(delta_n, dq) - ca.mtimes(M_C, ca.diag(kv))
    A1 = solve_columns(model.M, stiffness)
    A2 = solve_columns(model.M, damping)
    inputs = [
        (q_port(n), q), (dq_port(n), dq),
        (vector("ddq", n, "reference acceleration at the operating point (rad/s^2 or m/s^2)"), ddq),
        (vector("kp", n, "diagonal of Kp (1/s^2); the paper's G1 = -diag(kp)"), kp),
        (vector("kv", n, "diagonal of Kv (1/s); the paper's G2 = -diag(kv)"), kv),
        *extra_inputs,
    ]
    return ClosedLoop(inputs, A1, A2, system_matrix(A1, A2))


def scaled_controller(model: SymbolicModel, base_M: ca.SX, base_N: ca.SX, extra: list) -> ClosedLoop:
    """The closed loop with M_C = mc_scale .* base_M, N_C = nc_scale .* base_N (inputs)."""
    n = model.nq
    mc_scale = ca.SX.sym("mc_scale", n, n)
    nc_scale = ca.SX.sym("nc_scale", n)
    scales = [(Port("mc_scale", n, n, "elementwise scale of M_C = mc_scale .* M (1: exact; alpha, beta)"), mc_scale),
              (vector("nc_scale", n, "scale of each row of N_C = nc_scale .* N (1: exact, 0: none)"), nc_scale)]
    return closed_loop(model, mc_scale * base_M, nc_scale * base_N, scales + extra)


def scaled_own_model(model: SymbolicModel) -> ClosedLoop:
    """The closed loop whose controller uses the robot's own model, scaled (module doc)."""
    if model.p is None:
        return scaled_controller(model, model.M, model.N, [])
    pc = ca.SX.sym("pc", model.p.shape[0])
    own = ca.Function("own", [model.q, model.dq, model.p], [model.M, model.N])
    base_M, base_N = own(model.q, model.dq, pc)
    return scaled_controller(model, base_M, base_N,
                             [(vector("pc", model.p.shape[0], "the controller's parameters, in the order of p"), pc)])


def scaled_other_model(model: SymbolicModel, controller: SymbolicModel) -> ClosedLoop:
    """The closed loop whose controller uses another robot's model (same joints), scaled.

    Raises
    ------
    ValueError
        If the two models have different numbers of joints or either keeps symbolic
        parameters (the analysis compiles both sets of numbers in).
    """
    if controller.nq != model.nq:
        raise ValueError(f"the controller's model has {controller.nq} joints, the plant {model.nq}")
    if model.p is not None or controller.p is not None:
        raise ValueError("a second spec as the controller's model needs numeric parameters")
    other = ca.Function("other", [controller.q, controller.dq], [controller.M, controller.N])
    base_M, base_N = other(model.q, model.dq)
    return scaled_controller(model, base_M, base_N, [])


# -- one builder per emitted quantity --------------------------------------------------


def inertia_product_jacobian_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    u = ca.SX.sym("u", n)
    return make_function(model, "dMu_dq", [(q_port(n), model.q), (vector("u", n, "acceleration (rad/s^2 or m/s^2)"), u)],
                         [(Port("dMu_dq", n, n, "Jacobian d(M(q) u)/dq, u held (N m / rad)"),
                           ca.jacobian(ca.mtimes(model.M, u), model.q))],
                         "Jacobian of M(q) u with respect to q at fixed u (CasADi AD); with the "
                         "controller's parameters it is d(M_C u)/dq.")


def closed_loop_functions(model: SymbolicModel) -> list[GeneratedFunction]:
    """lin_A1, lin_A2 and lin_F: the linearised closed loop (module doc)."""
    loop = scaled_own_model(model)
    n = model.nq
    cite = "Egeland (1986) eqs (17)-(22) with model error (ctgen.codegen.linearise)."
    return [
        make_function(model, "lin_A1", loop.inputs,
                      [(Port("A1", n, n, "d(qdd)/dq of the closed loop (1/s^2)"), loop.A1)],
                      "A1 = M^-1 (d(dn)/dq + d(M_C ddq)/dq - d(M ddq)/dq - M_C Kp), dn = N_C - N, "
                      "M_C = mc_scale .* M(pc), N_C = nc_scale .* N(pc): " + cite),
        make_function(model, "lin_A2", loop.inputs,
                      [(Port("A2", n, n, "d(qdd)/d(dq) of the closed loop (1/s)"), loop.A2)],
                      "A2 = M^-1 (d(dn)/d(dq) - M_C Kv): " + cite),
        make_function(model, "lin_F", loop.inputs,
                      [(Port("F", 2 * n, 2 * n, "system matrix, states [q1, dq1, ..., qn, dqn]"), loop.F)],
                      "F = [[0, I], [A1, A2]] in the paper's state ordering (eqs 19-22): " + cite),
    ]


def linearisation_functions(model: SymbolicModel) -> list[GeneratedFunction]:
    """dMu_dq, lin_A1, lin_A2 and lin_F, emitted after the dynamics and the laws."""
    return [inertia_product_jacobian_function(model), *closed_loop_functions(model)]


# -- plant and controller parameters apart, batched for an analysis -------------------------


def plant_controller_loop(model: SymbolicModel) -> ClosedLoop:
    """The closed loop whose controller uses the model at its own parameters pc and whose
    plant uses p (M_C = M(q; pc), N_C = N(q, dq; pc); M, N at p); no scales.

    Inputs q, dq, ddq, kp, kv, pc; the plant's p is ``model.p`` (appended by a builder).

    Raises
    ------
    ValueError
        If the model's parameters are compiled in (``model.p`` is None).
    """
    if model.p is None:
        raise ValueError("separate plant and controller parameters need a model with symbolic parameters")
    pc = ca.SX.sym("pc", model.p.shape[0])
    own = ca.Function("own", [model.q, model.dq, model.p], [model.M, model.N])
    M_C, N_C = own(model.q, model.dq, pc)
    return closed_loop(model, M_C, N_C,
                       [(vector("pc", model.p.shape[0], "the controller's parameters, in the order of p"), pc)])


#: The batch entry point's arguments after the count, in order (C99 ``const double*`` each;
#: q, dq, ddq and p one per point, the others shared), then the outputs A1, A2 per point.
BATCH_ARGUMENTS = ("q", "dq", "ddq", "kp", "kv", "pc", "p")


def plant_controller_point(model: SymbolicModel) -> ca.Function:
    """``<robot>_robust_point``: A1, A2 of :func:`plant_controller_loop` at one point, inputs
    q, dq, ddq, kp, kv, pc, p; one Function with both outputs, so that they share M's factorisation."""
    loop = plant_controller_loop(model)
    inputs = [sx for _, sx in loop.inputs] + [model.p]
    names = [port.name for port, _ in loop.inputs] + ["p"]
    return ca.Function(f"{model.robot}_robust_point", inputs, ca.cse([ca.densify(loop.A1), ca.densify(loop.A2)]),
                       names, ["A1", "A2"])


_BATCH_LOOP = """
/* ctgen: A1 and A2 at count points. Per point k: q, dq, ddq at [k n], p at [k np]; kp, kv, pc
   shared; A1, A2 written column-major at [k n n]. Returns 0, or 1 if a point failed. */
CASADI_SYMBOL_EXPORT int {name}(long long count, const casadi_real* q, const casadi_real* dq,
                                const casadi_real* ddq, const casadi_real* kp, const casadi_real* kv,
                                const casadi_real* pc, const casadi_real* p, casadi_real* A1, casadi_real* A2);
CASADI_SYMBOL_EXPORT int {name}(long long count, const casadi_real* q, const casadi_real* dq,
                                const casadi_real* ddq, const casadi_real* kp, const casadi_real* kv,
                                const casadi_real* pc, const casadi_real* p, casadi_real* A1, casadi_real* A2) {{
  const casadi_real* arg[{sz_arg}];
  casadi_real* res[{sz_res}];
  casadi_int iw[{sz_iw}];
  casadi_real w[{sz_w}];
  long long k;
  for (k = 0; k < count; ++k) {{
    arg[0] = q + k * {n}; arg[1] = dq + k * {n}; arg[2] = ddq + k * {n};
    arg[3] = kp; arg[4] = kv; arg[5] = pc; arg[6] = p + k * {n_p};
    res[0] = A1 + k * {nn}; res[1] = A2 + k * {nn};
    if ({point}(arg, res, iw, w, 0)) return 1;
  }}
  return 0;
}}
"""


def batch_source(model: SymbolicModel) -> str:
    """C99 source of ``<robot>_robust_point`` and the loop ``<robot>_robust_batch(count, q, dq,
    ddq, kp, kv, pc, p, A1, A2)`` over any number of points (BATCH_ARGUMENTS), for an
    analysis; compiled through the build cache, never part of ``generated/``."""
    point = plant_controller_point(model)
    generator = ca.CodeGenerator(point.name(), {"with_header": False})
    generator.add(point)
    n, n_p = model.nq, model.p.shape[0]
    loop = _BATCH_LOOP.format(name=f"{model.robot}_robust_batch", point=point.name(), n=n, n_p=n_p, nn=n * n,
                              sz_arg=max(point.sz_arg(), 7), sz_res=max(point.sz_res(), 2),
                              sz_iw=max(point.sz_iw(), 1), sz_w=max(point.sz_w(), 1))
    # the file-local helpers static and the unused work arguments marked, as in emit
    return emit.make_helpers_static(emit.silence_unused_arguments(generator.dump())) + loop
