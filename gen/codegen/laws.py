"""Codegen, laws: the catalog of control laws, one record per law, ``ct_pd`` included.

The computed-torque-like family of Lewis et al. Table 3.4-1 / Fig. 3.4-6. Every law
tracks a reference (qr, dqr, ddqr) with the error e = qr - q and e' = dqr - dq; gains are
the diagonals of Kp, Kv, Ki as vectors. The laws with an integral term take the
controller state z = integral of e as an explicit input and return its derivative dz = e,
so the caller owns the integrator (z += Ts dz in a digital controller).

:data:`CONTROL_LAWS` is the only list of laws: the generated functions, the header's
``<R>_CONTROLLERS(X)`` X-macro (from which the C runtime's binding builds its table),
``ctgen simulate --controller`` and the docs all come from it. A record's ports follow
from its flags, in this order: q, dq, qr, dqr, [ddqr], [z], kp, kv, [ki], then p with
symbolic parameters.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from ctgen.codegen.functions import formulation_text
from ctgen.codegen.ports import (
    GeneratedFunction,
    dq_port,
    make_function,
    q_port,
    tau_port,
    vector,
)
from ctgen.dynamics.symbolic import SymbolicModel

#: Gains of the outer loop of computed torque act on accelerations (kp, kv, ki) ...
ACCELERATION_GAINS = ("1/s^2", "1/s", "1/s^3")
#: ... those of torque-level laws directly on torque.
TORQUE_GAINS = ("N m/rad", "N m s/rad", "N m/(rad s)")

_PID_STABILITY = (
    " Error dynamics per joint: e''' + kv e'' + kp e' + ki e = 0, stable (Routh-Hurwitz) "
    "if and only if kp > 0, kv > 0 and 0 < ki < kp kv."
)


@dataclass(frozen=True)
class LawTerms:
    """The SX quantities a law's torque is written in (see :class:`ControlLaw`)."""

    model: SymbolicModel
    e: ca.SX  # qr - q
    de: ca.SX  # dqr - dq
    ddqr: ca.SX
    z: ca.SX  # integral of e (laws with an integral state)
    kp: ca.SX
    kv: ca.SX
    ki: ca.SX


@dataclass(frozen=True)
class ControlLaw:
    """One control law.

    Attributes
    ----------
    name : str
        The generated function is ``<robot>_<name>``; ``ctgen simulate --controller NAME``.
    reference_acceleration : bool
        Takes ddqr (the computed-torque family does).
    integral : bool
        Takes the state z = integral of e and returns dz = e as a second output.
    gain_units : tuple of 3 str
        Units of kp, kv, ki (ACCELERATION_GAINS or TORQUE_GAINS).
    law : str
        The law in one line, for help texts and docs.
    doc : str
        The header's paragraph; ``{formulation}`` is replaced by how id is computed.
    torque : callable
        LawTerms -> SX torque (n, 1).
    """

    name: str
    reference_acceleration: bool
    integral: bool
    gain_units: tuple
    law: str
    doc: str
    torque: Callable[[LawTerms], ca.SX]


def approximate_model(model: SymbolicModel) -> tuple[ca.SX, ca.SX]:
    """The simplified model of ``ct_approx``: M_hat = diag(M(q)), N_hat = G(q).

    The diagonal of M is each joint's own effective inertia and G the static load; the
    couplings and the velocity terms are what the approximation drops. With
    ``--symbolic-params`` the law also takes its own parameter vector, so M_hat, N_hat
    can come from a second parameter set as well.
    """
    return ca.diag(ca.diag(model.M)), model.G


def _approximate_torque(t: LawTerms) -> ca.SX:
    m_hat, n_hat = approximate_model(t.model)
    return ca.mtimes(m_hat, t.ddqr + t.kv * t.de + t.kp * t.e) + n_hat


CONTROL_LAWS = (
    ControlLaw(
        "ct_pd", True, False, ACCELERATION_GAINS,
        "tau = M (ddqr + Kv e' + Kp e) + N (eq. 3.4-14)",
        "PD computed torque (Lewis et al. eq. 3.4-14): "
        "tau = M(q) (ddqr + Kv (dqr - dq) + Kp (qr - q)) + N(q, dq), by {formulation}.",
        lambda t: t.model.inverse_dynamics(t.ddqr + t.kv * t.de + t.kp * t.e)),
    ControlLaw(
        "ct_pid", True, True, ACCELERATION_GAINS,
        "tau = M (ddqr + Kv e' + Kp e + Ki z) + N, dz/dt = e",
        "PID computed torque (Lewis et al. Fig. 3.4-6, Table 3.4-1): "
        "tau = M(q) (ddqr + Kv e' + Kp e + Ki z) + N(q, dq), dz/dt = e, by {formulation}." + _PID_STABILITY,
        lambda t: t.model.inverse_dynamics(t.ddqr + t.kv * t.de + t.kp * t.e + t.ki * t.z)),
    ControlLaw(
        "pd_gravity", False, False, TORQUE_GAINS,
        "tau = Kv e' + Kp e + G(q)",
        "PD plus gravity (Lewis et al. Table 3.4-1): tau = Kv e' + Kp e + G(q); "
        "no inertia or velocity terms, so tracking of a moving reference is only "
        "approximate (a set point is reached exactly).",
        lambda t: t.kv * t.de + t.kp * t.e + t.model.G),
    ControlLaw(
        "pd_joint", False, False, TORQUE_GAINS,
        "tau = Kv e' + Kp e (independent joint PD, no model)",
        "Independent joint PD, classical control without a model (Lewis et al. "
        "Table 3.4-1): tau = Kv e' + Kp e; gravity leaves a steady error.",
        lambda t: t.kv * t.de + t.kp * t.e),
    ControlLaw(
        "pid_joint", False, True, TORQUE_GAINS,
        "tau = Kv e' + Kp e + Ki z, dz/dt = e (independent joint PID)",
        "Independent joint PID, classical control without a model (Lewis et al. "
        "Table 3.4-1): tau = Kv e' + Kp e + Ki z, dz/dt = e; the integral removes "
        "the steady error of a constant load such as gravity at a set point.",
        lambda t: t.kv * t.de + t.kp * t.e + t.ki * t.z),
    ControlLaw(
        "ct_approx", True, False, ACCELERATION_GAINS,
        "tau = M_hat (ddqr + Kv e' + Kp e) + N_hat, M_hat = diag(M(q)), N_hat = G(q)",
        "Approximate computed torque (Lewis et al. Table 3.4-1): "
        "tau = M_hat (ddqr + Kv e' + Kp e) + N_hat with M_hat = diag(M(q)) and "
        "N_hat = G(q); the neglected terms act as a disturbance (eq. 3.4-27).",
        _approximate_torque),
)

#: The law ``ctgen simulate`` and the demo use unless told otherwise (Example 3.4-1).
DEFAULT_LAW = "ct_pd"


def law_names() -> tuple[str, ...]:
    return tuple(law.name for law in CONTROL_LAWS)


def law(name: str) -> ControlLaw:
    """The catalog's record called ``name``; KeyError if there is none."""
    for candidate in CONTROL_LAWS:
        if candidate.name == name:
            return candidate
    raise KeyError(name)


def law_function(model: SymbolicModel, control_law: ControlLaw) -> GeneratedFunction:
    """The generated function of one law: its ports from the record's flags, its torque
    (and dz = e for a law with an integral state)."""
    n = model.nq
    qr, dqr, ddqr = ca.SX.sym("qr", n), ca.SX.sym("dqr", n), ca.SX.sym("ddqr", n)
    z = ca.SX.sym("z", n)
    kp, kv, ki = ca.SX.sym("kp", n), ca.SX.sym("kv", n), ca.SX.sym("ki", n)
    p_unit, v_unit, i_unit = control_law.gain_units
    inputs = [(q_port(n), model.q), (dq_port(n), model.dq),
              (vector("qr", n, "reference positions"), qr),
              (vector("dqr", n, "reference velocities"), dqr)]
    if control_law.reference_acceleration:
        inputs.append((vector("ddqr", n, "reference accelerations"), ddqr))
    if control_law.integral:
        inputs.append((vector("z", n, "controller state: integral of e = qr - q (rad s or m s)"), z))
    inputs += [(vector("kp", n, f"diagonal of Kp ({p_unit})"), kp),
               (vector("kv", n, f"diagonal of Kv ({v_unit})"), kv)]
    if control_law.integral:
        inputs.append((vector("ki", n, f"diagonal of Ki ({i_unit})"), ki))
    e = qr - model.q
    terms = LawTerms(model, e, dqr - model.dq, ddqr, z, kp, kv, ki)
    outputs = [(tau_port(n), control_law.torque(terms))]
    if control_law.integral:
        outputs.append((vector("dz", n, "dz/dt = e, the derivative of z (rad or m)"), e))
    doc = control_law.doc.format(formulation=formulation_text(model))
    return make_function(model, control_law.name, inputs, outputs, doc)


def law_functions(model: SymbolicModel) -> list[GeneratedFunction]:
    """Every law of the catalog, in catalog order."""
    return [law_function(model, control_law) for control_law in CONTROL_LAWS]


def controller_list_macro(robot: str) -> str:
    """``#define <R>_CONTROLLERS(X) X(ct_pd, 1, 0) ...``: every law as X(name, takes ddqr,
    has an integral state), in catalog order, for C code that binds them all (the
    runtime's robot_binding.c builds its controller table from it)."""
    entries = " ".join(f"X({c.name}, {int(c.reference_acceleration)}, {int(c.integral)})" for c in CONTROL_LAWS)
    return ("/* Every control law above as X(name, takes ddqr, has the integral state z),\n"
            " * <r>_<name> being its C name. */\n"
            f"#define {robot.upper()}_CONTROLLERS(X) {entries}\n")
