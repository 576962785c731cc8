"""Codegen, laws: the catalog of control laws, one record per law, ``ct_pd`` included.

The joint-space laws are the computed-torque-like family of Lewis et al. Table 3.4-1 /
Fig. 3.4-6. Every one tracks a reference (qr, dqr, ddqr) with the error e = qr - q and
e' = dqr - dq; gains are the diagonals of Kp, Kv, Ki as vectors. The laws with an
integral term take the controller state z = integral of e as an explicit input and
return its derivative dz = e, so the caller owns the integrator (z += Ts dz in a digital
controller).

The task-space laws (``space = "task"``) track a pose of the tip frame: position pr,
rotation Rr, twist dxr and acceleration ddxr (6-vectors, linear then angular, base
coordinates), with the task error e_x = [pr - p; rotation vector of Rr R^T] over the task
rows of :func:`ctgen.codegen.kinematics.task_rows`, and hold a posture qr in the null
space. They exist for every chain (not for explicit dynamics).

:data:`CONTROL_LAWS` is the only list of laws, joint and task: the generated functions,
the header's ``<R>_CONTROLLERS(X)`` (joint laws) and ``<R>_TASK_CONTROLLERS(X)`` (task
laws) X-macros, from which the C runtime's binding builds its one table, ``ctgen simulate
--controller`` and the docs all come from it. A joint law's ports follow from its flags,
in this order: q, dq, qr, dqr, [ddqr], [z], kp, kv, [ki]; a task law's are
:data:`TASK_PORTS`; then p with symbolic parameters.

The adaptive laws (``space = "adaptive"``, of a chain) estimate the model on line: their
state is theta_hat, the standard parameters of ctgen.dynamics.regressor (the regressor's
columns), an explicit input whose derivative is a second output, like z; their ports are
q, dq, qr, dqr, ddqr, theta_hat, their own gains, gamma (:func:`adaptive_law_function`).
The C runtime's loop does not integrate theta_hat yet, so the header's controller lists
and ``ctgen simulate`` leave them out; a caller integrates it as it would z.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from ctgen.codegen.functions import formulation_text, ldl_solve
from ctgen.codegen.kinematics import (
    frame_kinematics,
    frame_text,
    has_kinematics,
    rotation_vector,
    task_rows,
    task_rows_text,
)
from ctgen.codegen.ports import (
    GeneratedFunction,
    Port,
    dq_port,
    make_function,
    q_port,
    tau_port,
    vector,
)
from ctgen.dynamics.regressor import length_powers, standard_count, standard_names
from ctgen.dynamics.slotine_li import slotine_li_terms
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
class TaskTerms:
    """The SX quantities a task-space law's torque is written in, over the task rows.

    Attributes
    ----------
    model : SymbolicModel
    J : casadi.SX, shape (m, n)
        The task rows of the tip's geometric Jacobian.
    acceleration : casadi.SX, shape (m, 1)
        ddx_r + Kv (dx_r - J dq) + Kp e_x - J' dq: the joint-space part J ddq must equal.
    posture : casadi.SX, shape (n, 1)
        The null-space posture acceleration kp_null (qr - q) - kv_null dq.
    damping : casadi.SX
        lambda of the damped least-squares inverse (m or rad scale; 0 for the exact one).
    """

    model: SymbolicModel
    J: ca.SX
    acceleration: ca.SX
    posture: ca.SX
    damping: ca.SX


@dataclass(frozen=True)
class AdaptiveTerms:
    """The SX quantities an adaptive law is written in.

    Attributes
    ----------
    model : SymbolicModel
        Its chain and algebra; the law's own model is ``theta``, not the model's numbers.
    e, de, ddqr : casadi.SX, shape (n, 1)
        qr - q, dqr - dq and the reference acceleration.
    theta : casadi.SX, shape (13 n, 1)
        The estimate theta_hat of the standard parameters (ctgen.dynamics.regressor).
    gains : dict of str to casadi.SX
        The law's gains by port name, shape (n, 1) each.
    gamma : casadi.SX, shape (13 n, 1)
        The diagonal of the adaptation gain Gamma; 0 holds an entry of theta_hat fixed.
    ddq : casadi.SX, shape (n, 1), or None
        The measured accelerations, for a law that reads them (``measured_acceleration``).
    """

    model: SymbolicModel
    e: ca.SX
    de: ca.SX
    ddqr: ca.SX
    theta: ca.SX
    gains: dict
    gamma: ca.SX
    ddq: ca.SX | None = None


def _slotine_li(t: AdaptiveTerms) -> tuple[ca.SX, ca.SX]:
    """Slotine and Li (1987): s = e' + Lambda e, tau = Yr(q, dq, dqr + Lambda e, ddqr +
    Lambda e') theta_hat + Kd s, dtheta_hat/dt = Gamma Yr^T s, both from one O(n)
    recursion (:func:`ctgen.dynamics.slotine_li.slotine_li_terms`; the reference velocity
    dqr + Lambda e is dq + s): Yr is never formed, nothing differentiated."""
    lam, kd = t.gains["lambda"], t.gains["kd"]
    s = t.de + lam * t.e
    estimate, rate = slotine_li_terms(t.model.chain, t.model.algebra, s, t.ddqr + lam * t.de, t.theta)
    return estimate + kd * s, t.gamma * rate


def _inverse_dynamics_of(t: AdaptiveTerms, ddq) -> ca.SX:
    """M(q) ddq + N(q, dq) at the estimate theta_hat: the Slotine-Li recursion at s = 0,
    where Yr(q, dq, dq, ddq) is the standard regressor Y(q, dq, ddq)."""
    zero = ca.SX.zeros(t.model.nq, 1)
    return slotine_li_terms(t.model.chain, t.model.algebra, zero, ddq, t.theta)[0]


def _adaptive_ct(t: AdaptiveTerms) -> tuple[ca.SX, ca.SX]:
    """Craig, Hsu and Sastry (1987) with Lyapunov's filtered error: tau = M_hat (ddqr + Kv
    e' + Kp e) + N_hat at theta_hat, dtheta_hat/dt = Gamma Y(q, dq, ddq)^T M_hat^-1 z with z =
    B^T P x = p12 e + p22 e' (:func:`lyapunov_blocks`) and ddq the measured accelerations.
    Y^T w is the reverse-mode gradient of w^T (M ddq + N) in theta (linear in theta, so
    theta drops out), M_hat the Jacobian of the torque in the acceleration."""
    kp, kv = t.gains["kp"], t.gains["kv"]
    n = t.model.nq
    acceleration = ca.SX.sym("a", n)
    m_hat = ca.jacobian(_inverse_dynamics_of(t, acceleration), acceleration)
    _, p12, p22 = lyapunov_blocks(kp, kv)
    w = ldl_solve(m_hat, p12 * t.e + p22 * t.de)
    rate = ca.jtimes(_inverse_dynamics_of(t, t.ddq), t.theta, w, True)
    return _inverse_dynamics_of(t, t.ddqr + kv * t.de + kp * t.e), t.gamma * rate


@dataclass(frozen=True)
class RobustTerms:
    """The SX quantities a robust law is written in: a joint law's e, e', ddqr, kp, kv
    (shape (n, 1)) and the scalars rho, the bound on the model error's acceleration
    (rad/s^2), and eps, the boundary layer (rad/s, the unit of B^T P x)."""

    model: SymbolicModel
    e: ca.SX
    de: ca.SX
    ddqr: ca.SX
    kp: ca.SX
    kv: ca.SX
    rho: ca.SX
    eps: ca.SX


def lyapunov_blocks(kp, kv):
    """P of A^T P + P A = -I for one joint's error x = (e, e'), A = [[0, 1], [-kp, -kv]], in
    closed form: (p11, p12, p22) = (kp p22 + kv / (2 kp), 1 / (2 kp), (1 + 1 / kp) / (2 kv)).
    Elementwise, for numbers or SX alike (the robust law and its ultimate bound)."""
    p12 = 1 / (2 * kp)
    p22 = (1 + 1 / kp) / (2 * kv)
    return kp * p22 + kv * p12, p12, p22


def _robust_ct(t: RobustTerms) -> ca.SX:
    """tau = M (ddqr + Kv e' + Kp e + w) + N, w = rho z / max(|z|, eps), z = B^T P x."""
    _, p12, p22 = lyapunov_blocks(t.kp, t.kv)
    z = p12 * t.e + p22 * t.de
    w = t.rho * z / ca.fmax(ca.norm_2(z), t.eps)
    return t.model.inverse_dynamics(t.ddqr + t.kv * t.de + t.kp * t.e + w)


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
        LawTerms (joint laws) or TaskTerms (task laws) -> SX torque (n, 1).
    space : {"joint", "task", "adaptive", "robust"}
        What the law tracks: a joint reference, a pose of the tip frame, a joint
        reference with the model's parameters estimated on line (:class:`AdaptiveTerms`;
        ``torque`` returns the torque and the estimate's derivative), or a joint reference
        with a robust outer loop against a bounded model error (:class:`RobustTerms`).
    gains : tuple of (str, str)
        An adaptive law's gains besides gamma, each a vector over the joints: (port name,
        unit).
    measured_acceleration : bool
        An adaptive law whose update reads the measured accelerations ddq (an input after
        gamma); its gains are then the computed-torque kp, kv.
    """

    name: str
    reference_acceleration: bool
    integral: bool
    gain_units: tuple
    law: str
    doc: str
    torque: Callable[[LawTerms], ca.SX]
    space: str = "joint"
    gains: tuple = ()
    measured_acceleration: bool = False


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


def _damped_solve(t: TaskTerms, b: ca.SX) -> ca.SX:
    """(J J^T + lambda^2 I)^-1 b: the damped least-squares core, m x m, by LDL^T."""
    m = t.J.shape[0]
    return ldl_solve(ca.mtimes(t.J, t.J.T) + t.damping * t.damping * ca.SX.eye(m), b)


def _resolved_acceleration_torque(t: TaskTerms) -> ca.SX:
    """tau = M (J# a + (I - J# J) ddq_0) + N with J# = J^T (J J^T + lambda^2 I)^-1."""
    task = ca.mtimes(t.J.T, _damped_solve(t, t.acceleration))
    null = t.posture - ca.mtimes(t.J.T, _damped_solve(t, ca.mtimes(t.J, t.posture)))
    return t.model.inverse_dynamics(task + null)


def _operational_space_torque(t: TaskTerms) -> ca.SX:
    """tau = J^T F + (I - J^T Jbar^T) M ddq_0, F = Lambda (a + J M^-1 N) = Lambda a + mu + p,
    Jbar = M^-1 J^T Lambda; with Jbar^T M ddq_0 = Lambda J ddq_0 this is
    J^T Lambda (a + J M^-1 N - J ddq_0) + M ddq_0, Lambda = (J M^-1 J^T + lambda^2 I)^-1."""
    M, N, J = t.model.M, t.model.N, t.J
    m = J.shape[0]
    solved = ldl_solve(M, ca.horzcat(J.T, N))  # M^-1 [J^T, N]
    inverse_inertia = ca.mtimes(J, solved[:, :m]) + t.damping * t.damping * ca.SX.eye(m)
    force = ldl_solve(inverse_inertia, t.acceleration + ca.mtimes(J, solved[:, m]) - ca.mtimes(J, t.posture))
    return ca.mtimes(J.T, force) + ca.mtimes(M, t.posture)


_TASK_DOC = (
    " The task error is e_x = [pr - p; rotation vector of Rr R^T] (base coordinates; the rotation "
    "vector because it is the angle-axis error itself, its rate is w_r - w to first order, and it "
    "is what the CSV logs), over the task rows {rows}; the posture term ddq_0 = kp_null (qr - q) - "
    "kv_null dq acts in the null space of J only. With the exact model, lambda = 0 and J of full "
    "row rank the task error obeys e'' + Kv e' + Kp e = 0 in position (rotation: to first order).")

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
    ControlLaw(
        "ct_task", True, False, ACCELERATION_GAINS,
        "tau = M (J# (ddxr + Kv e_x' + Kp e_x - J' dq) + (I - J# J) ddq_0) + N, J# damped least squares",
        "Task-space computed torque, resolved acceleration control (Luh, Walker and Paul 1980): "
        "tau = M(q) (J# (ddxr + Kv (dxr - J dq) + Kp e_x - J' dq) + (I - J# J) ddq_0) + N(q, dq), "
        "J# = J^T (J J^T + lambda^2 I)^-1 (damped least squares: bounded at a singularity), by "
        "{formulation}." + _TASK_DOC,
        _resolved_acceleration_torque, "task"),
    ControlLaw(
        "osc", True, False, ACCELERATION_GAINS,
        "tau = J^T (Lambda (ddxr + Kv e_x' + Kp e_x) + mu + p) + (I - J^T Jbar^T) M ddq_0",
        "Operational-space control (Khatib 1987): tau = J^T F + (I - J^T Jbar^T) M(q) ddq_0, "
        "F = Lambda (ddxr + Kv (dxr - J dq) + Kp e_x) + mu + p, Lambda = (J M^-1 J^T + lambda^2 I)^-1, "
        "mu + p = Lambda (J M^-1 N - J' dq) (Coriolis, gravity and friction seen at the tip), "
        "Jbar = M^-1 J^T Lambda (the dynamically consistent inverse)." + _TASK_DOC,
        _operational_space_torque, "task"),
    ControlLaw(
        "slotine_li", True, False, ("1/s", "N m s/rad", ""),
        "s = e' + Lambda e, tau = Yr theta_hat + Kd s, dtheta_hat/dt = Gamma Yr^T s (Slotine and Li 1987)",
        "Adaptive control of Slotine and Li (1987): s = e' + Lambda e, tau = Yr(q, dq, dqr + Lambda e, "
        "ddqr + Lambda e') theta_hat + Kd s, dtheta_hat/dt = Gamma Yr^T s, Yr the Slotine-Li regressor "
        "(Yr theta = M ddq_r + C(q, dq) dq_r + G + F(dq), C Christoffel's) in the standard parameters "
        "theta (<r>_regressor's columns). theta_hat is controller state the caller owns and integrates, "
        "like ct_pid's z; an entry whose gamma is 0 stays where it starts. With the plant's parameters in "
        "the span of theta, V = s^T M s / 2 + theta_tilde^T Gamma^-1 theta_tilde / 2 has dV/dt = -s^T Kd s: "
        "s and e go to zero whatever theta_hat starts at.",
        _slotine_li, "adaptive", gains=(("lambda", "1/s"), ("kd", "N m s/rad"))),
    ControlLaw(
        "adaptive_ct", True, False, ACCELERATION_GAINS,
        "tau = M_hat (ddqr + Kv e' + Kp e) + N_hat, dtheta_hat/dt = Gamma Y(q, dq, ddq)^T M_hat^-1 z "
        "(Craig, Hsu and Sastry 1987)",
        "Adaptive computed torque of Craig, Hsu and Sastry (1987), the computed-torque family's own: "
        "tau = M_hat(q) (ddqr + Kv e' + Kp e) + N_hat(q, dq) with M_hat, N_hat the model at the estimate "
        "theta_hat of the standard parameters (<r>_regressor's columns), dtheta_hat/dt = Gamma Y(q, dq, "
        "ddq)^T M_hat^-1 z, z = B^T P x = p12 e + p22 e' per joint with P of A^T P + P A = -I as for "
        "robust_ct, Y the regressor (Y theta = M ddq + N) at the measured accelerations ddq. The error "
        "obeys e'' + Kv e' + Kp e = M_hat^-1 Y (theta - theta_hat), and V = x^T P x + theta_tilde^T "
        "Gamma^-1 theta_tilde has dV/dt = -|x|^2: e goes to zero while M_hat stays invertible (bound "
        "theta_hat). theta_hat is controller state the caller owns; ddq is read by the update only.",
        _adaptive_ct, "adaptive", gains=(("kp", "1/s^2"), ("kv", "1/s")), measured_acceleration=True),
    ControlLaw(
        "robust_ct", True, False, ACCELERATION_GAINS,
        "tau = M (ddqr + Kv e' + Kp e + w) + N, w = rho z / max(|z|, eps), z = B^T P x (robust outer loop)",
        "Robust computed torque, the outer loop of Lewis et al. (the saturation-type robust term of "
        "Corless and Leitmann, Spong and Vidyasagar): tau = M(q) (ddqr + Kv e' + Kp e + w) + N(q, dq), "
        "w = rho z / |z| outside the boundary layer |z| <= eps and rho z / eps inside, z = B^T P x per "
        "joint = p12 e + p22 e' with P of A^T P + P A = -I for x = (e, e'), A = [[0, 1], [-kp, -kv]] "
        "(p12 = 1/(2 kp), p22 = (1 + 1/kp)/(2 kv)); by {formulation}. If the model error's acceleration "
        "eta = M_plant^-1 ((M_plant - M) u + N_plant - N) stays within rho, V = x^T P x decreases "
        "outside |x|^2 <= rho eps / 2: e is uniformly ultimately bounded (docs/controllers.md).",
        _robust_ct, "robust"),
)

#: The inputs of every task-space law, in order (then p with symbolic parameters).
TASK_PORTS = ("q", "dq", "pr", "Rr", "dxr", "ddxr", "qr", "kp", "kv", "kp_null", "kv_null", "damping")

#: The law ``ctgen simulate`` and the demo use unless told otherwise (Example 3.4-1).
DEFAULT_LAW = "ct_pd"


def law_names(space: str | None = None) -> tuple[str, ...]:
    """Names of the catalog's laws, of one ``space`` ("joint" or "task") if given."""
    return tuple(law.name for law in CONTROL_LAWS if space in (None, law.space))


def law(name: str) -> ControlLaw:
    """The catalog's record called ``name``; KeyError if there is none."""
    for candidate in CONTROL_LAWS:
        if candidate.name == name:
            return candidate
    raise KeyError(name)


def law_function(model: SymbolicModel, control_law: ControlLaw) -> GeneratedFunction:
    """The generated function of one law: its ports from the record's flags, its torque
    (and dz = e for a law with an integral state)."""
    if control_law.space == "task":
        return task_law_function(model, control_law)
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


def task_law_function(model: SymbolicModel, control_law: ControlLaw) -> GeneratedFunction:
    """The generated function of a task-space law (ports :data:`TASK_PORTS`)."""
    n = model.nq
    rows = task_rows(model)
    tip = frame_kinematics(model, model.chain.tip)
    pr, Rr = ca.SX.sym("pr", 3), ca.SX.sym("Rr", 3, 3)
    dxr, ddxr, kp, kv = (ca.SX.sym(name, 6) for name in ("dxr", "ddxr", "kp", "kv"))
    qr, kp_null, kv_null = ca.SX.sym("qr", n), ca.SX.sym("kp_null", n), ca.SX.sym("kv_null", n)
    damping = ca.SX.sym("damping")
    p_unit, v_unit, _ = control_law.gain_units
    inputs = [(q_port(n), model.q), (dq_port(n), model.dq),
              (vector("pr", 3, f"reference position of the tip frame ({frame_text(model.chain.tip)}) in the base frame (m)"), pr),
              (Port("Rr", 3, 3, "reference rotation of the tip frame, column-major like fk's R"), Rr),
              (vector("dxr", 6, "reference twist: velocity (m/s) then angular velocity (rad/s), base coordinates"), dxr),
              (vector("ddxr", 6, "reference acceleration (m/s^2, rad/s^2), base coordinates"), ddxr),
              (vector("qr", n, "null-space posture (rad or m)"), qr),
              (vector("kp", 6, f"diagonal of Kp on x, y, z, rx, ry, rz ({p_unit}); rows outside the task unused"), kp),
              (vector("kv", 6, f"diagonal of Kv ({v_unit})"), kv),
              (vector("kp_null", n, f"posture stiffness ({p_unit})"), kp_null),
              (vector("kv_null", n, f"posture damping ({v_unit})"), kv_null),
              (vector("damping", 1, "lambda of the damped least-squares inverse (m); 0: exact inverse"), damping)]
    error = ca.vertcat(pr - tip.position, rotation_vector(ca.mtimes(Rr, tip.rotation.T)))
    twist = ca.mtimes(tip.jacobian, model.dq)
    acceleration = ddxr + kv * (dxr - twist) + kp * error - tip.drift
    rows = list(rows)
    terms = TaskTerms(model, tip.jacobian[rows, :], acceleration[rows], kp_null * (qr - model.q) - kv_null * model.dq,
                      damping)
    doc = control_law.doc.format(formulation=formulation_text(model), rows=task_rows_text(tuple(rows)))
    return make_function(model, control_law.name, inputs, [(tau_port(n), control_law.torque(terms))], doc)


def robust_law_function(model: SymbolicModel, control_law: ControlLaw) -> GeneratedFunction:
    """The generated function of a robust law: inputs q, dq, qr, dqr, ddqr, kp, kv, rho, eps;
    output tau."""
    n = model.nq
    qr, dqr, ddqr, kp, kv = (ca.SX.sym(name, n) for name in ("qr", "dqr", "ddqr", "kp", "kv"))
    rho, eps = ca.SX.sym("rho"), ca.SX.sym("eps")
    p_unit, v_unit, _ = control_law.gain_units
    inputs = [(q_port(n), model.q), (dq_port(n), model.dq), (vector("qr", n, "reference positions"), qr),
              (vector("dqr", n, "reference velocities"), dqr), (vector("ddqr", n, "reference accelerations"), ddqr),
              (vector("kp", n, f"diagonal of Kp ({p_unit})"), kp), (vector("kv", n, f"diagonal of Kv ({v_unit})"), kv),
              (vector("rho", 1, "bound on the model error's acceleration |eta| (rad/s^2); 0: ct_pd"), rho),
              (vector("eps", 1, "boundary layer of z = B^T P x (rad/s), > 0"), eps)]
    terms = RobustTerms(model, qr - model.q, dqr - model.dq, ddqr, kp, kv, rho, eps)
    doc = control_law.doc.format(formulation=formulation_text(model))
    return make_function(model, control_law.name, inputs, [(tau_port(n), control_law.torque(terms))], doc)


def adaptive_law_function(model: SymbolicModel, control_law: ControlLaw) -> GeneratedFunction:
    """The generated function of an adaptive law: inputs q, dq, qr, dqr, ddqr, theta_hat,
    its gains, gamma; outputs tau and dtheta_hat."""
    n, width = model.nq, standard_count(model.nq)
    qr, dqr, ddqr = (ca.SX.sym(name, n) for name in ("qr", "dqr", "ddqr"))
    theta, gamma = ca.SX.sym("theta_hat", width), ca.SX.sym("gamma", width)
    gains = {name: ca.SX.sym(name, n) for name, _ in control_law.gains}
    inputs = [(q_port(n), model.q), (dq_port(n), model.dq), (vector("qr", n, "reference positions"), qr),
              (vector("dqr", n, "reference velocities"), dqr), (vector("ddqr", n, "reference accelerations"), ddqr),
              (vector("theta_hat", width, "controller state: the estimate of the standard parameters, "
                                          "<r>_regressor's columns (10 per body, then fv, fc, Ia per joint)"), theta)]
    inputs += [(vector(name, n, f"diagonal of {name} ({unit})"), gains[name]) for name, unit in control_law.gains]
    inputs.append((vector("gamma", width, "diagonal of the adaptation gain Gamma, per entry of theta_hat "
                                          "(0 holds the entry)"), gamma))
    ddq = ca.SX.sym("ddq", n) if control_law.measured_acceleration else None
    if ddq is not None:
        inputs.append((vector("ddq", n, "measured joint accelerations (rad/s^2), read by dtheta_hat only"), ddq))
    terms = AdaptiveTerms(model, qr - model.q, dqr - model.dq, ddqr, theta, gains, gamma, ddq)
    tau, rate = control_law.torque(terms)
    outputs = [(tau_port(n), tau), (vector("dtheta_hat", width, "dtheta_hat/dt, the estimate's derivative"), rate)]
    return make_function(model, control_law.name, inputs, outputs, control_law.doc)


def law_functions(model: SymbolicModel) -> list[GeneratedFunction]:
    """Every law of the catalog that ``model`` has, in catalog order (no task or adaptive
    law without a chain)."""
    out = []
    for control_law in CONTROL_LAWS:
        if control_law.space == "adaptive":
            if model.chain is not None:
                out.append(adaptive_law_function(model, control_law))
        elif control_law.space == "robust":
            out.append(robust_law_function(model, control_law))
        elif control_law.space == "joint" or has_kinematics(model):
            out.append(law_function(model, control_law))
    return out


def controller_list_macro(robot: str, quantities: tuple, nq: int) -> str:
    """``#define <R>_CONTROLLERS(X) X(ct_pd, 1, 0) ...``: every joint law as X(name, takes
    ddqr, has an integral state), and ``<R>_TASK_CONTROLLERS(X) X(ct_task) X(osc)`` every
    task law among ``quantities`` (the emitted ones; empty for explicit dynamics), in
    catalog order, for C code that binds them all (the runtime's robot_binding.c builds
    its controller table from them)."""
    upper = robot.upper()
    entries = " ".join(f"X({c.name}, {int(c.reference_acceleration)}, {int(c.integral)})"
                       for c in CONTROL_LAWS if c.space == "joint")
    tasks = " ".join(f"X({c.name})" for c in CONTROL_LAWS if c.space == "task" and c.name in quantities)
    return (_joint_and_task_macros(upper, entries, tasks, quantities)
            + adaptive_macros(upper, tuple(c for c in CONTROL_LAWS
                                           if c.space == "adaptive" and c.name in quantities),
                              nq, "theta" in quantities)
            + "/* Every robust law above as X(name): inputs q, dq, qr, dqr, ddqr, kp, kv, rho, eps. */\n"
            + f"#define {upper}_ROBUST_CONTROLLERS(X) "
            + " ".join(f"X({c.name})" for c in CONTROL_LAWS if c.space == "robust") + "\n")


def _joint_and_task_macros(upper: str, entries: str, tasks: str, quantities: tuple) -> str:
    return ("/* Every joint-space control law above as X(name, takes ddqr, has the integral state z),\n"
            " * <r>_<name> being its C name. */\n"
            f"#define {upper}_CONTROLLERS(X) {entries}\n"
            "/* Every task-space control law above as X(name); they all take the inputs of <r>_ct_task.\n"
            " * <R>_HAS_KINEMATICS: 1 when <r>_fk, <r>_J, <r>_Jdot_dq and <r>_Lambda exist (a chain). */\n"
            f"#define {upper}_TASK_CONTROLLERS(X){' ' if tasks else ''}{tasks}\n"
            f"#define {upper}_HAS_KINEMATICS {int('fk' in quantities)}\n")


def adaptive_macros(upper: str, laws_emitted: tuple, nq: int, has_theta: bool) -> str:
    """``<R>_ADAPTIVE_CONTROLLERS(X) X(slotine_li, 0) X(adaptive_ct, 1)``, every adaptive law
    of ``laws_emitted`` (ControlLaw records) as X(name, an adaptive computed torque: gains kp,
    kv and the measured ddq); ``<R>_NTHETA``, the length of their estimate theta_hat (0
    without bodies), and ``<R>_THETA_NAMES``, its entries' names (the regressor's columns),
    for the runtime's binding and the CSV columns ``theta_hat.<name>``."""
    laws = " ".join(f"X({c.name}, {int(c.measured_acceleration)})" for c in laws_emitted)
    theta = standard_names(nq) if has_theta else ()
    text = ("/* Every adaptive law above as X(name, computed torque): inputs q, dq, qr, dqr, ddqr, theta_hat,\n"
            " * two gains (lambda, kd; with computed torque 1: kp, kv), gamma, then (computed torque 1) the\n"
            " * measured ddq; outputs tau and dtheta_hat. <R>_NTHETA: the length of theta_hat, <r>_theta's\n"
            " * output (0 without bodies); <R>_THETA_NAMES: its entries, <r>_regressor's columns. */\n"
            f"#define {upper}_ADAPTIVE_CONTROLLERS(X){' ' if laws else ''}{laws}\n"
            f"#define {upper}_NTHETA {len(theta)}\n")
    if theta:
        text += f"#define {upper}_THETA_NAMES {{{', '.join(f'{chr(34)}{name}{chr(34)}' for name in theta)}}}\n"
        text += ("/* The power k of the length in each entry's unit, kg m^k: an adaptive computed torque's\n"
                 " * default Gamma scales by it (ctgen_defaults.h). */\n"
                 f"#define {upper}_THETA_LENGTH_POWERS {{{', '.join(str(k) for k in length_powers(nq))}}}\n")
    return text
