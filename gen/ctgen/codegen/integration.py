"""Codegen, integration: one step of the plant and its Jacobian, the pieces an iLQR, MPC or
EKF loop calls.

    <r>_step(q, dq, tau, h) -> q_next, dq_next
    <r>_step_jacobian(q, dq, tau, h) -> dx_next_dx (2n x 2n), dx_next_dtau (2n x n)

The step is the C runtime's classical RK4 (runtime_c/rk4.c, ``ctgen_rk4_step_mech``) of the
emitted ``fd`` with tau held over the step, written operation for operation as rk4.c
evaluates it, with x = [q; dq]:

    k1 = f(x), k2 = f(x + (h/2) k1), k3 = f(x + (h/2) k2), k4 = f(x + h k3),
    x_next = x + (h/6) (k1 + 2 (k2 + k3) + k4),     f(x) = [dq; fd(q, dq, tau)],

with h/2 computed as 0.5 h and h/6 as h / 6. So the two agree bit for bit when compiled
without floating-point contraction (``-ffp-contract=off``, what ``-std=c99`` selects in gcc;
a fused multiply-add rounds once where the other rounds twice). Only RK4 is emitted: it is
what the runtime integrates and what ``ctgen validate`` checks; a semi-implicit Euler step
is two lines over ``fd`` (dq += h fd, q += h dq) and its Jacobian two over ``fd_derivatives``.

The Jacobian is the chain rule through the four stages with each stage's
d f/dx = [[0, I], [dddq/dq, dddq/d(dq)]] and df/dtau = [0; M^-1] from the emitted
fd_derivatives (:func:`step_jacobian_function` says why not CasADi's AD of the step).
"""

from __future__ import annotations

import casadi as ca

from ctgen.codegen.ports import (
    GeneratedFunction,
    Port,
    dq_port,
    make_function,
    q_port,
    tau_port,
    vector,
    with_parameters,
)
from ctgen.dynamics.symbolic import SymbolicModel


def step_port() -> Port:
    return Port("h", 1, 1, "step length (s), tau held over it")


def rk4_stages(rhs, x: ca.SX, h: ca.SX) -> tuple[list, ca.SX]:
    """The four stage states and x_next of rk4.c's step of dx/dt = rhs(x); the stage
    states x_1 = x, x_2, x_3, x_4 and their slopes k_i = rhs(x_i) as a list of pairs."""
    half = 0.5 * h
    sixth = h / 6
    x1 = x
    k1 = rhs(x1)
    x2 = x + half * k1
    k2 = rhs(x2)
    x3 = x + half * k2
    k3 = rhs(x3)
    x4 = x + h * k3
    k4 = rhs(x4)
    x_next = x + sixth * (k1 + 2 * (k2 + k3) + k4)
    return [(x1, k1), (x2, k2), (x3, k3), (x4, k4)], x_next


def mechanical_rhs(model: SymbolicModel, accel, tau: ca.SX):
    """x -> [dq; accel(q, dq, tau)] for x = [q; dq]."""
    n = model.nq

    def rhs(x):
        return ca.vertcat(x[n:], accel(x[:n], x[n:], tau))

    return rhs


def step_function(model: SymbolicModel, fd: GeneratedFunction) -> GeneratedFunction:
    """``<r>_step(q, dq, tau, h) -> q_next, dq_next``, RK4 of the emitted ``fd``."""
    n = model.nq
    tau, h = ca.SX.sym("tau", n), ca.SX.sym("h")
    _, x_next = rk4_stages(mechanical_rhs(model, with_parameters(model, fd.function), tau),
                           ca.vertcat(model.q, model.dq), h)
    return make_function(model, "step", step_inputs(model, tau, h),
                         [(vector("q_next", n, "joint positions after the step (rad or m)"), x_next[:n]),
                          (vector("dq_next", n, "joint velocities after the step (rad/s or m/s)"), x_next[n:])],
                         "One step of the plant: the C runtime's classical RK4 of fd with tau held "
                         "(agrees with ctgen_rk4_step_mech bit for bit without FMA contraction).")


def step_inputs(model: SymbolicModel, tau: ca.SX, h: ca.SX) -> list:
    n = model.nq
    return [(q_port(n), model.q), (dq_port(n), model.dq), (tau_port(n), tau), (step_port(), h)]


def stage_partials(model: SymbolicModel, fd: ca.Function, fd_derivatives: ca.Function) -> ca.Function:
    """(q, dq, tau[, p]) -> (ddq, dddq_dq, dddq_ddq, Minv): what the chain rule needs at
    each stage, in one SX function so that ddq and its derivatives share their work."""
    n = model.nq
    tau = ca.SX.sym("tau", n)
    args = [model.q, model.dq, tau] + ([] if model.p is None else [model.p])
    outputs = ca.cse([ca.densify(fd(*args)), *fd_derivatives(*args)])
    return ca.Function(f"{model.robot}_step_jacobian_stage", args, outputs)


def chain_rule_jacobian(stage: ca.Function, n: int, x: ca.MX, tau: ca.MX, h: ca.MX,
                        extra: list) -> tuple[ca.MX, ca.MX]:
    """d x_next/dx and d x_next/dtau through rk4.c's stages, with ``stage`` of
    :func:`stage_partials` called at each: dk_i/dx = A_i (I + c_i dk_(i-1)/dx), with
    A_i = [[0, I], [dddq/dq, dddq/d(dq)]] at x_i, and dk_i/dtau = A_i c_i dk_(i-1)/dtau
    + [0; M^-1]."""

    def rhs(x_i):
        return ca.vertcat(x_i[n:], stage(x_i[:n], x_i[n:], tau, *extra)[0])

    stages, _ = rk4_stages(rhs, x, h)
    factors = (None, 0.5 * h, 0.5 * h, h)
    weights = (1, 2, 2, 1)
    eye = ca.MX.eye(2 * n)
    total_x, total_tau = ca.MX.zeros(2 * n, 2 * n), ca.MX.zeros(2 * n, n)
    dk_x = dk_tau = None
    for (x_i, _), factor, weight in zip(stages, factors, weights):
        _, a_q, a_dq, minv = stage(x_i[:n], x_i[n:], tau, *extra)
        dxi_dx = eye if dk_x is None else eye + factor * dk_x
        dxi_dtau = ca.MX.zeros(2 * n, n) if dk_tau is None else factor * dk_tau
        dk_x = ca.vertcat(dxi_dx[n:, :], a_q @ dxi_dx[:n, :] + a_dq @ dxi_dx[n:, :])
        dk_tau = ca.vertcat(dxi_dtau[n:, :], a_q @ dxi_dtau[:n, :] + a_dq @ dxi_dtau[n:, :] + minv)
        total_x += weight * dk_x
        total_tau += weight * dk_tau
    sixth = h / 6
    return eye + sixth * total_x, sixth * total_tau


def step_jacobian_function(model: SymbolicModel, fd: GeneratedFunction,
                           fd_derivatives: GeneratedFunction) -> GeneratedFunction:
    """``<r>_step_jacobian(q, dq, tau, h) -> dx_next_dx, dx_next_dtau`` by the chain rule
    through the stages (:func:`chain_rule_jacobian`).

    It is built in MX, calling :func:`stage_partials` four times, so that the C has the
    stage's body once, not four copies: the Panda's (34507 operations) compiles in 2.3 s
    (gcc -O2); inlined into one SX body it took 31 s (at 47434, with the reverse-AD
    fd_derivatives of the time). CasADi's AD of the step's SX graph, the other form, is
    4.4 times larger (151765); it is not built, as its CSE alone takes 1.6 s.
    """
    n = model.nq
    stage = stage_partials(model, fd.function, fd_derivatives.function)
    q, dq, tau, h = (ca.MX.sym(name, rows) for name, rows in (("q", n), ("dq", n), ("tau", n), ("h", 1)))
    inputs = [(q_port(n), q), (dq_port(n), dq), (tau_port(n), tau), (step_port(), h)]
    extra = [] if model.p is None else [ca.MX.sym("p", model.p.shape[0])]
    d_x, d_tau = chain_rule_jacobian(stage, n, ca.vertcat(q, dq), tau, h, extra)
    return make_function(model, "step_jacobian", inputs,
                         [(Port("dx_next_dx", 2 * n, 2 * n, "d(q_next, dq_next)/d(q, dq), rows and columns [q; dq]"), d_x),
                          (Port("dx_next_dtau", 2 * n, n, "d(q_next, dq_next)/dtau, rows [q; dq]"), d_tau)],
                         "Jacobian of one step of the plant (<r>_step), by the chain rule through "
                         "the four RK4 stages with fd and fd_derivatives at each.",
                         parameters=extra[0] if extra else None)
