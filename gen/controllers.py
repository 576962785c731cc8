"""Stage 5, functions (control laws): the computed-torque-like controllers of Lewis et al.
Table 3.4-1 / Fig. 3.4-6 as CasADi Functions, one builder per emitted law.

Every law tracks a reference (qr, dqr, ddqr) with the error e = qr - q and
e' = dqr - dq; gains are the diagonals of Kp, Kv, Ki as vectors. The laws with an
integral term take the controller state z = integral of e as an explicit input and
return its derivative dz = e, so the caller owns the integrator (z += Ts dz in a
digital controller). ``ct_pd`` itself stays in :mod:`gen.functions`.
"""

from __future__ import annotations

import casadi as ca

from gen.functions import GeneratedFunction, SymbolicModel, _dq, _make, _q, _vector

#: The controllers this module emits, in header order (``ct_pd`` precedes them).
CONTROLLER_QUANTITIES = ("ct_pid", "pd_gravity", "pd_joint", "pid_joint", "ct_approx")

_PID_STABILITY = (
    " Error dynamics per joint: e''' + kv e'' + kp e' + ki e = 0, stable (Routh-Hurwitz) "
    "if and only if kp > 0, kv > 0 and 0 < ki < kp kv."
)


def _tau(n):
    return _vector("tau", n, "joint torques or forces (N m or N)")


def _reference_ports(model: SymbolicModel, with_acceleration: bool) -> tuple[list, ca.SX, ca.SX, ca.SX]:
    """(ports, e, e', ddqr): the state and reference inputs every law starts with."""
    n = model.nq
    qr, dqr, ddqr = ca.SX.sym("qr", n), ca.SX.sym("dqr", n), ca.SX.sym("ddqr", n)
    ports = [(_q(n), model.q), (_dq(n), model.dq),
             (_vector("qr", n, "reference positions"), qr),
             (_vector("dqr", n, "reference velocities"), dqr)]
    if with_acceleration:
        ports.append((_vector("ddqr", n, "reference accelerations"), ddqr))
    return ports, qr - model.q, dqr - model.dq, ddqr


def _integral_port(n: int) -> tuple:
    z = ca.SX.sym("z", n)
    return (_vector("z", n, "controller state: integral of e = qr - q (rad s or m s)"), z), z


def _gain_ports(n: int, units: str, integral: bool) -> tuple[list, ca.SX, ca.SX, ca.SX | None]:
    """Ports kp, kv[, ki] with their units; returns (ports, kp, kv, ki or None)."""
    kp, kv = ca.SX.sym("kp", n), ca.SX.sym("kv", n)
    p_unit, v_unit, i_unit = units
    ports = [(_vector("kp", n, f"diagonal of Kp ({p_unit})"), kp),
             (_vector("kv", n, f"diagonal of Kv ({v_unit})"), kv)]
    ki = None
    if integral:
        ki = ca.SX.sym("ki", n)
        ports.append((_vector("ki", n, f"diagonal of Ki ({i_unit})"), ki))
    return ports, kp, kv, ki


#: Gains of the outer loop of computed torque act on accelerations ...
_ACCELERATION_GAINS = ("1/s^2", "1/s", "1/s^3")
#: ... those of torque-level laws directly on torque.
_TORQUE_GAINS = ("N m/rad", "N m s/rad", "N m/(rad s)")


def _dz(n):
    return _vector("dz", n, "dz/dt = e, the derivative of z (rad or m)")


def computed_torque_pid_function(model: SymbolicModel) -> GeneratedFunction:
    """PID computed torque, tau = M (ddqr + Kv e' + Kp e + Ki z) + N, dz/dt = e."""
    n = model.nq
    ports, e, de, ddqr = _reference_ports(model, with_acceleration=True)
    z_port, z = _integral_port(n)
    gains, kp, kv, ki = _gain_ports(n, _ACCELERATION_GAINS, integral=True)
    tau = model.inverse_dynamics(ddqr + kv * de + kp * e + ki * z)  # the chosen formulation, as ct_pd
    return _make(model, "ct_pid", [*ports, z_port, *gains], [(_tau(n), tau), (_dz(n), e)],
                 "PID computed torque (Lewis et al. Fig. 3.4-6, Table 3.4-1): "
                 "tau = M(q) (ddqr + Kv e' + Kp e + Ki z) + N(q, dq), dz/dt = e." + _PID_STABILITY)


def pd_gravity_function(model: SymbolicModel) -> GeneratedFunction:
    """PD plus gravity, tau = Kv e' + Kp e + G(q)."""
    n = model.nq
    ports, e, de, _ = _reference_ports(model, with_acceleration=False)
    gains, kp, kv, _ = _gain_ports(n, _TORQUE_GAINS, integral=False)
    return _make(model, "pd_gravity", [*ports, *gains], [(_tau(n), kv * de + kp * e + model.G)],
                 "PD plus gravity (Lewis et al. Table 3.4-1): tau = Kv e' + Kp e + G(q); "
                 "no inertia or velocity terms, so tracking of a moving reference is only "
                 "approximate (a set point is reached exactly).")


def pd_joint_function(model: SymbolicModel) -> GeneratedFunction:
    """Independent joint PD, tau = Kv e' + Kp e (no model)."""
    n = model.nq
    ports, e, de, _ = _reference_ports(model, with_acceleration=False)
    gains, kp, kv, _ = _gain_ports(n, _TORQUE_GAINS, integral=False)
    return _make(model, "pd_joint", [*ports, *gains], [(_tau(n), kv * de + kp * e)],
                 "Independent joint PD, classical control without a model (Lewis et al. "
                 "Table 3.4-1): tau = Kv e' + Kp e; gravity leaves a steady error.")


def pid_joint_function(model: SymbolicModel) -> GeneratedFunction:
    """Independent joint PID, tau = Kv e' + Kp e + Ki z, dz/dt = e (no model)."""
    n = model.nq
    ports, e, de, _ = _reference_ports(model, with_acceleration=False)
    z_port, z = _integral_port(n)
    gains, kp, kv, ki = _gain_ports(n, _TORQUE_GAINS, integral=True)
    return _make(model, "pid_joint", [*ports, z_port, *gains],
                 [(_tau(n), kv * de + kp * e + ki * z), (_dz(n), e)],
                 "Independent joint PID, classical control without a model (Lewis et al. "
                 "Table 3.4-1): tau = Kv e' + Kp e + Ki z, dz/dt = e; the integral removes "
                 "the steady error of a constant load such as gravity at a set point.")


def approximate_model(model: SymbolicModel) -> tuple[ca.SX, ca.SX]:
    """The simplified model of ``ct_approx``: M_hat = diag(M(q)), N_hat = G(q).

    The diagonal of M is each joint's own effective inertia and G the static load; the
    couplings and the velocity terms are what the approximation drops. With
    ``--symbolic-params`` the law also takes its own parameter vector, so M_hat, N_hat
    can come from a second parameter set as well.
    """
    return ca.diag(ca.diag(model.M)), model.G


def approximate_computed_torque_function(model: SymbolicModel) -> GeneratedFunction:
    """Approximate computed torque, tau = M_hat (ddqr + Kv e' + Kp e) + N_hat."""
    n = model.nq
    ports, e, de, ddqr = _reference_ports(model, with_acceleration=True)
    gains, kp, kv, _ = _gain_ports(n, _ACCELERATION_GAINS, integral=False)
    m_hat, n_hat = approximate_model(model)
    tau = ca.mtimes(m_hat, ddqr + kv * de + kp * e) + n_hat
    return _make(model, "ct_approx", [*ports, *gains], [(_tau(n), tau)],
                 "Approximate computed torque (Lewis et al. Table 3.4-1): "
                 "tau = M_hat (ddqr + Kv e' + Kp e) + N_hat with M_hat = diag(M(q)) and "
                 "N_hat = G(q); the neglected terms act as a disturbance (eq. 3.4-27).")


def controller_functions(model: SymbolicModel) -> list[GeneratedFunction]:
    """The computed-torque-like laws beside ``ct_pd``, in CONTROLLER_QUANTITIES order."""
    return [
        computed_torque_pid_function(model),
        pd_gravity_function(model),
        pd_joint_function(model),
        pid_joint_function(model),
        approximate_computed_torque_function(model),
    ]
