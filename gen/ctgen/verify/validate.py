"""Verify, validate: every generated C function against independent numeric references.

References: numeric recursive Newton-Euler (``ctgen.verify.numeric_reference``, a second formulation), the
identities of rigid-body dynamics (M symmetric positive definite, Mdot - 2C skew,
fd(id(q, dq, a)) = a) and central finite differences for the Jacobians. The generated C
is compiled and called through ctypes at seeded random states.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ctgen.build import host
from ctgen.build.cache import cached_generation
from ctgen.build.targets import TASK_CONDITION_MAX, task_condition
from ctgen.codegen.kinematics import task_rows
from ctgen.codegen.pipeline import symbolic_model
from ctgen.common.verification import (
    EXACT_TOLERANCE,
    FD_STEP,
    FD_TOLERANCE,
    SCALE_FLOOR,
    Check,
    Report,
    central_difference,
    derivative_error,
    random_states,
    relative_error,
    solve_error,
)
from ctgen.simulate import mujoco_plant
from ctgen.spec.types import RobotSpec
from ctgen.verify.numeric_reference import NewtonEuler


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """Axis times angle of a rotation matrix by way of its unit quaternion (Shepperd's
    choice of the largest component): a route independent of the generated law's."""
    trace = np.trace(R)
    candidates = [trace, R[0, 0], R[1, 1], R[2, 2]]
    k = int(np.argmax(candidates))
    if k == 0:
        w = 0.5 * np.sqrt(1 + trace)
        v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (4 * w)
    else:
        i, j, m = k - 1, k % 3, (k + 1) % 3
        v = np.zeros(3)
        v[i] = 0.5 * np.sqrt(1 + 2 * R[i, i] - trace)
        w = (R[m, j] - R[j, m]) / (4 * v[i])
        v[j] = (R[j, i] + R[i, j]) / (4 * v[i])
        v[m] = (R[m, i] + R[i, m]) / (4 * v[i])
    if w < 0:
        w, v = -w, -v
    norm = np.linalg.norm(v)
    return v * (2 * np.arctan2(norm, w) / norm) if norm > 0 else 2 * v


def _task_inputs(rng, n: int, p: np.ndarray, R: np.ndarray) -> tuple:
    """Seeded task-law inputs near the pose (p, R): pr, Rr, dxr, ddxr, qr, kp, kv, kp_null, kv_null."""
    turn = rng.uniform(-0.3, 0.3, 3)
    angle = np.linalg.norm(turn)
    K = np.array([[0, -turn[2], turn[1]], [turn[2], 0, -turn[0]], [-turn[1], turn[0], 0]]) / angle
    Rr = (np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K) @ R
    return (p + rng.uniform(-0.05, 0.05, 3), Rr, rng.uniform(-0.5, 0.5, 6), rng.uniform(-2, 2, 6),
            rng.uniform(-1, 1, n), rng.uniform(50, 150, 6), rng.uniform(10, 30, 6),
            rng.uniform(5, 40, n), rng.uniform(2, 10, n))


#: The checks a near-singular state is set aside for: Lambda and the task laws, through
#: (J_t M^-1 J_t^T)^-1, which is not defined at a singularity of J_t.
NEAR_SINGULAR_CHECKS = ("Lambda", "ct_task", "osc")


@dataclass
class SetAside:
    """States a report did not judge some checks at, and why."""

    quantities: tuple
    count: int
    reason: str

    def line(self, samples: int) -> str:
        return f"{', '.join(self.quantities)}: {self.count} of {samples} states set aside as {self.reason}"


@dataclass
class ValidationReport(Report):
    """A :class:`Report` that also says how many states it set aside, for which checks."""

    set_aside: list = field(default_factory=list)

    def table(self) -> str:
        """:meth:`Report.table` with a line per :class:`SetAside` before the verdict."""
        rows = super().table().splitlines()
        return "\n".join(rows[:-1] + [s.line(self.samples) for s in self.set_aside] + rows[-1:])

    def to_dict(self) -> dict:
        return {**super().to_dict(), "set_aside": [asdict(s) for s in self.set_aside]}


def near_singular(count: int) -> SetAside:
    """The states :func:`kinematics_checks` set aside."""
    return SetAside(NEAR_SINGULAR_CHECKS, count,
                    f"near-singular (cond(J_t M^-1 J_t^T), unit diagonal, > {TASK_CONDITION_MAX:g})")


def scaled_inverse_residual(task_inertia: np.ndarray, mobility: np.ndarray) -> float:
    """max |(D^-1 Lambda D^-1) (D A D) - I|, D = diag(A)^-1/2: the residual of Lambda as
    the inverse of A = J_t M^-1 J_t^T in units-free coordinates (task_condition's scaling).

    Unscaled, Lambda A - I = D^-1 (that residual) D mixes rows in m and rad, and carries
    the ratio of D's entries (1e2 and more on the Puma 560) on top of rounding; scaled, it
    is rounding amplified by the condition task_condition measures, and a wrong Lambda
    still leaves a residual of order 1.
    """
    d = 1 / np.sqrt(np.diag(mobility))
    scaled = (np.asarray(task_inertia) / d[:, None] / d[None, :]) @ (d[:, None] * mobility * d[None, :])
    return float(np.abs(scaled - np.eye(len(d))).max())


def kinematics_checks(lib, references: dict, samples: int, seed: int, names: dict) -> tuple[list[Check], SetAside]:
    """fk, J, Jdot_dq, Lambda and the task laws of ``lib`` against ``references``, and the
    states set aside for NEAR_SINGULAR_CHECKS (``task_condition`` of J_t M^-1 J_t^T above
    TASK_CONDITION_MAX: Lambda is not defined there, the laws need damping).

    Parameters
    ----------
    lib : GeneratedLibrary
        With KINEMATICS and M.
    references : dict
        ``pose(q) -> (p, R)``, ``jacobian(q)`` (None: central differences of pose),
        ``drift(q, dq)`` (None: central differences of the C J along dq), ``M(q)``,
        ``N(q, dq)``, ``nq``, ``rows`` (the task rows).
    names : dict
        How each reference is named in the report.
    """
    checks = {
        "fk": Check("fk", names["fk"], EXACT_TOLERANCE),
        "J": Check("J", names["J"], EXACT_TOLERANCE if references["jacobian"] else FD_TOLERANCE),
        "Jdot_dq": Check("Jdot_dq", names["Jdot_dq"], EXACT_TOLERANCE if references["drift"] else FD_TOLERANCE),
        "fk_J": Check("fk_J", "the fk reference above, and J (checked above)", EXACT_TOLERANCE),
        "Lambda": Check("Lambda", "residual of Lambda (J M^-1 J^T) = I, unit diagonal", TASK_TOLERANCE),
        "ct_task": Check("ct_task", "J fd(tau) + J' dq = the commanded task acceleration", TASK_TOLERANCE),
        "osc": Check("osc", "J fd(tau) + J' dq = the commanded task acceleration", TASK_TOLERANCE),
    }
    rows = list(references["rows"])
    rng = np.random.default_rng(seed + 2)
    set_aside = 0
    for q, dq, _, _ in random_states(references["nq"], samples, seed):
        p, R = lib["fk"](q)
        p_ref, R_ref = references["pose"](q)
        checks["fk"].record(max(relative_error(p, p_ref), relative_error(R, R_ref)))
        J = lib["J"](q)[0]
        together = lib["fk_J"](q)
        checks["fk_J"].record(max(relative_error(together[0], p_ref), relative_error(together[1], R_ref),
                                  relative_error(together[2], J)))
        if references["jacobian"]:
            J_ref = references["jacobian"](q)
            checks["J"].record(relative_error(J, J_ref))
        else:
            linear = central_difference(lambda x: references["pose"](x)[0], q)
            dR = central_difference(lambda x: references["pose"](x)[1].ravel(order="F"), q)
            angular = np.array([[(dR[:, j].reshape(3, 3, order="F") @ R_ref.T)[a, b] for j in range(len(q))]
                                for a, b in ((2, 1), (0, 2), (1, 0))])
            checks["J"].record(derivative_error(J, np.vstack([linear, angular]), np.concatenate([p_ref, R_ref.ravel()])))
        drift = lib["Jdot_dq"](q, dq)[0]
        if references["drift"]:
            checks["Jdot_dq"].record(relative_error(drift, references["drift"](q, dq)))
        else:
            fd = central_difference(lambda h, q=q, dq=dq: lib["J"](q + h[0] * dq)[0] @ dq, np.zeros(1)).ravel()
            checks["Jdot_dq"].record(derivative_error(drift, fd, J @ dq))
        M, N, Jt = references["M"](q), references["N"](q, dq), J[rows]
        inverse = Jt @ np.linalg.solve(M, Jt.T)
        if task_condition(inverse) > TASK_CONDITION_MAX:
            set_aside += 1  # near a singularity: Lambda is not defined there, the laws need damping
            continue
        checks["Lambda"].record(scaled_inverse_residual(lib["Lambda"](q)[0], inverse))
        inputs = _task_inputs(rng, len(q), p_ref, R_ref)
        pr, Rr, dxr, ddxr, _, kp, kv, _, _ = inputs
        error = np.concatenate([pr - p_ref, rotation_vector(Rr @ R_ref.T)])
        commanded = (ddxr + kv * (dxr - J @ dq) + kp * error)[rows]
        for law in ("ct_task", "osc"):
            tau = lib[law](q, dq, *inputs, np.zeros(1))[0]
            achieved = (J @ np.linalg.solve(M, tau - N) + drift)[rows]
            checks[law].record(relative_error(achieved, commanded))
    return list(checks.values()), near_singular(set_aside)

QUANTITIES = ("M", "N", "G", "C", "fd", "id", "dN_dq", "dN_ddq", "ct_pd")
#: The derivatives of the dynamics and one step of the plant (ctgen.codegen.dynamics_derivatives,
#: ctgen.codegen.integration).
DERIVATIVES = ("id_derivatives", "fd_derivatives", "step", "step_jacobian")
#: The step length the step and its Jacobian are checked at (s): the runtime's default
#: loop step is 1e-3; 1e-2 makes the RK4 terms of h^2 .. h^4 count in the comparison.
CHECK_STEP = 1e-2
#: The step's increment x_next - x against RK4 of a reference fd: four solves each off by
#: rounding amplified by cond(M) (1e4 on wrists with small inertias), so the Pinocchio
#: tolerance and not EXACT_TOLERANCE, relative to the increment.
STEP_TOLERANCE = 1e-9
#: The tip's kinematics and the task-space laws, checked on every chain.
KINEMATICS = ("fk", "J", "fk_J", "Jdot_dq", "Lambda", "ct_task", "osc")
#: Task-space laws and Lambda go through (J M^-1 J^T)^-1: rounding grows with its
#: condition number (ctgen.build.targets.task_condition, units divided out); states where
#: it exceeds TASK_CONDITION_MAX (the one threshold ``ctgen build --run`` sets aside
#: near-singular inputs by too) are set aside and counted, and the rest are held to
#: rounding amplified by it (1e-16 x 1e6, two orders of margin).
TASK_TOLERANCE = 1e-8


def rk4_step(accel, q, dq, tau, h: float) -> tuple[np.ndarray, np.ndarray]:
    """One classical RK4 step of qdd = accel(q, dq, tau) with tau held (numpy), the
    reference of the generated ``step``."""
    n = len(q)

    def rhs(x):
        return np.concatenate([x[n:], accel(x[:n], x[n:], tau)])

    x = np.concatenate([q, dq])
    k1 = rhs(x)
    k2 = rhs(x + 0.5 * h * k1)
    k3 = rhs(x + 0.5 * h * k2)
    k4 = rhs(x + h * k3)
    x_next = x + h / 6 * (k1 + 2 * (k2 + k3) + k4)
    return x_next[:n], x_next[n:]


def derivative_residual(M, dddq_dx, dtau_dx, tau) -> float:
    """|M dddq/dx + dtau/dx| of forward dynamics' derivative (M ddq + N = tau held,
    differentiated in x), relative to the larger of its two terms and of the torque whose
    central differences give dtau/dx (their rounding scales with it)."""
    first = np.asarray(M) @ np.asarray(dddq_dx)
    scale = max(np.abs(M).max() * np.abs(dddq_dx).max(), np.abs(dtau_dx).max(), np.abs(tau).max(), SCALE_FLOOR)
    return float(np.abs(first + dtau_dx).max() / scale)


def increment_error(lib, accel, q, dq, tau) -> float:
    """Relative error of the generated step's increment (q+ - q, dq+ - dq) against
    :func:`rk4_step` of ``accel`` at CHECK_STEP."""
    out = np.concatenate([np.ravel(v) for v in lib["step"](q, dq, tau, CHECK_STEP)])
    ref = np.concatenate(rk4_step(accel, q, dq, tau, CHECK_STEP))
    x = np.concatenate([q, dq])
    return relative_error(out - x, ref - x)


def step_jacobian_errors(lib, q, dq, tau) -> float:
    """Error of step_jacobian against central differences of the generated step, in
    (q, dq) and in tau, relative to the larger of the Jacobian and the step's value."""
    n = len(q)

    def step_of(x, torque):
        return np.concatenate([np.ravel(v) for v in lib["step"](x[:n], x[n:], torque, CHECK_STEP)])

    x = np.concatenate([q, dq])
    d_x, d_tau = lib["step_jacobian"](q, dq, tau, CHECK_STEP)
    value = step_of(x, tau)
    return max(derivative_error(d_x, central_difference(lambda y: step_of(y, tau), x), value),
               derivative_error(d_tau, central_difference(lambda t: step_of(x, t), tau), value))


def validation_report(robot: str, samples: int, checks: list, kinematics: tuple) -> ValidationReport:
    """The report of ``checks`` and of :func:`kinematics_checks`' result ``kinematics``."""
    kinematic_checks, set_aside = kinematics
    return ValidationReport(robot, samples, checks + kinematic_checks, [set_aside])


def validate(spec: RobotSpec, samples: int = 200, seed: int = 1, generated_dir=None) -> ValidationReport:
    """Run every check on the generated C of ``spec``; return the report.

    Parameters
    ----------
    spec : RobotSpec
    samples : int
        Random states per check.
    seed : int
    generated_dir : path, optional
        Where the generated C is; by default it is generated into the build cache.
    """
    if generated_dir is None:
        generated_dir, _ = cached_generation(spec)
    lib = host.load_library(generated_dir, spec.name, QUANTITIES + DERIVATIVES + KINEMATICS)
    ne = NewtonEuler(spec)
    n = spec.nq
    rne = "recursive Newton-Euler (numpy)"
    checks = {
        "M": Check("M", "RNEA columns id(q,0,e_i) - id(q,0,0)", EXACT_TOLERANCE),
        "N": Check("N", f"{rne}, id(q,dq,0)", EXACT_TOLERANCE),
        "G": Check("G", f"{rne}, id(q,0,0)", EXACT_TOLERANCE),
        "C": Check("C", "C dq = V, RNEA without gravity and friction", EXACT_TOLERANCE),
        "id": Check("id", rne, EXACT_TOLERANCE),
        "fd": Check("fd", "residual of M_rnea qdd = tau - N_rnea", EXACT_TOLERANCE),
        "fd_id": Check("fd", "identity fd(q, dq, id(q, dq, a)) = a, residual", EXACT_TOLERANCE),
        "ct_pd": Check("ct_pd", "M_rnea u + N_rnea, u = ddqr + kv e' + kp e", EXACT_TOLERANCE),
        "dN_dq": Check("dN_dq", "central differences of RNEA N", FD_TOLERANCE),
        "dN_ddq": Check("dN_ddq", "central differences of RNEA N", FD_TOLERANCE),
        "sym": Check("M", "symmetry, |M - M^T| / |M|", EXACT_TOLERANCE),
        "pd": Check("M", "positive definite: 1 if min eig <= 0", 0.0),
        "skew": Check("C", "Mdot - 2C skew (Mdot by central diff.)", FD_TOLERANCE),
        "dtau": Check("id_derivatives", "central differences of RNEA id in q and dq", FD_TOLERANCE),
        "dtau_M": Check("id_derivatives", "its M against RNEA columns", EXACT_TOLERANCE),
        "dddq": Check("fd_derivatives", "M_rnea dddq/dx + d id/dx = 0 (central diff. of RNEA at ddq = fd)",
                      FD_TOLERANCE),
        "Minv": Check("fd_derivatives", "its Minv: residual of M_rnea Minv = I", EXACT_TOLERANCE),
        "step": Check("step", f"RK4 (numpy) of M_rnea^-1 (tau - N_rnea), h = {CHECK_STEP:g}, increment",
                      STEP_TOLERANCE),
        "step_jacobian": Check("step_jacobian", "central differences of the generated step", FD_TOLERANCE),
    }
    rng = np.random.default_rng(seed + 1)
    for q, dq, qdd, tau in random_states(n, samples, seed):
        M = lib["M"](q)[0]
        M_ref = ne.inertia_matrix(q)
        N_ref = ne.nonlinear_terms(q, dq)
        G_ref = ne.gravity_terms(q)
        checks["M"].record(relative_error(M, M_ref))
        checks["N"].record(relative_error(lib["N"](q, dq)[0], N_ref))
        checks["G"].record(relative_error(lib["G"](q)[0], G_ref))
        C = lib["C"](q, dq)[0]
        V_ref = ne.inverse_dynamics(q, dq, np.zeros(n), gravity=False, friction=False)
        # V sums terms of size |dM/dq| |dq|^2 ~ |M| |dq|^2 that cancel near singular poses
        checks["C"].record(relative_error(C @ dq, V_ref, np.abs(M).max() * np.abs(dq).max() ** 2))
        checks["id"].record(relative_error(lib["id"](q, dq, qdd)[0], ne.inverse_dynamics(q, dq, qdd)))
        checks["fd"].record(solve_error(M_ref, lib["fd"](q, dq, tau)[0], tau - N_ref))
        round_trip = lib["fd"](q, dq, lib["id"](q, dq, qdd)[0])[0]
        checks["fd_id"].record(solve_error(M_ref, round_trip, M_ref @ qdd))
        qr, dqr, ddqr = rng.uniform(-1, 1, (3, n))
        kp, kv = rng.uniform(10, 200, n), rng.uniform(5, 40, n)
        u = ddqr + kv * (dqr - dq) + kp * (qr - q)
        checks["ct_pd"].record(relative_error(lib["ct_pd"](q, dq, qr, dqr, ddqr, kp, kv)[0], M_ref @ u + N_ref))
        checks["dN_dq"].record(derivative_error(
            lib["dN_dq"](q, dq)[0], central_difference(lambda x: ne.nonlinear_terms(x, dq), q), N_ref))
        checks["dN_ddq"].record(derivative_error(
            lib["dN_ddq"](q, dq)[0], central_difference(lambda x: ne.nonlinear_terms(q, x), dq), N_ref))
        checks["sym"].record(relative_error(M, M.T))
        checks["pd"].record(0.0 if np.linalg.eigvalsh(M).min() > 0 else 1.0)
        M_dot = (lib["M"](q + FD_STEP * dq)[0] - lib["M"](q - FD_STEP * dq)[0]) / (2 * FD_STEP)
        S = M_dot - 2 * C
        # relative to the size of Mdot: S + S^T must vanish for skew-symmetric S
        checks["skew"].record(float(np.abs(S + S.T).max() / max(np.abs(M_dot).max(), SCALE_FLOOR)))
        dtau_dq, dtau_ddq, M_id = lib["id_derivatives"](q, dq, qdd)
        tau_ref = ne.inverse_dynamics(q, dq, qdd)
        checks["dtau"].record(max(
            derivative_error(dtau_dq, central_difference(lambda x: ne.inverse_dynamics(x, dq, qdd), q), tau_ref),
            derivative_error(dtau_ddq, central_difference(lambda x: ne.inverse_dynamics(q, x, qdd), dq), tau_ref)))
        checks["dtau_M"].record(relative_error(M_id, M_ref))
        dddq_dq, dddq_ddq, Minv = lib["fd_derivatives"](q, dq, tau)
        # the residual of M ddq + N = tau differentiated, not the forward error, which
        # grows with cond(M) (the Puma's: 5e-8 against central differences of the solve)
        ddq_at = ne.forward_dynamics(q, dq, tau)
        checks["dddq"].record(max(
            derivative_residual(M_ref, dddq_dq, central_difference(lambda x: ne.inverse_dynamics(x, dq, ddq_at), q),
                                tau),
            derivative_residual(M_ref, dddq_ddq, central_difference(lambda x: ne.inverse_dynamics(q, x, ddq_at), dq),
                                tau)))
        checks["Minv"].record(solve_error(M_ref, Minv, np.eye(n)))
        checks["step"].record(increment_error(lib, ne.forward_dynamics, q, dq, tau))
        checks["step_jacobian"].record(step_jacobian_errors(lib, q, dq, tau))
    tip = spec.frame(spec.tip_frame)
    offset = np.array(tip.offset.subs(spec.parameter_values).evalf(), dtype=float)

    def pose(q):
        T = ne.frame_pose(q, tip.body, offset)
        return T[:3, 3], T[:3, :3]

    references = {"pose": pose, "jacobian": None, "drift": None, "M": ne.inertia_matrix, "N": ne.nonlinear_terms,
                  "nq": n, "rows": task_rows_of(spec)}
    names = {"fk": "product of the chain's transforms (numpy)", "J": "central differences of the numpy fk",
             "Jdot_dq": "central differences of J along dq"}
    return validation_report(spec.name, samples, list(checks.values()),
                             kinematics_checks(lib, references, samples, seed, names))


def task_rows_of(spec: RobotSpec) -> tuple:
    """The task rows of the generated laws (ctgen.codegen.kinematics.task_rows)."""
    return task_rows(symbolic_model(spec))
#: Pinocchio and ctgen are independent double-precision implementations of different
#: algorithms (ABA against an LDL^T solve, for instance), and ctgen snaps URDF angles within
#: 30 ulps of k pi/2: 1e-9 relative is the agreement the issue asks for.
PINOCCHIO_TOLERANCE = 1e-9


def validate_against_pinocchio(spec: RobotSpec, samples: int = 1000, seed: int = 1,
                               locks: dict | None = None) -> ValidationReport:
    """Every generated function against Pinocchio's algorithms on the same arm.

    The code is generated without friction, which Pinocchio does not model.
    """
    from ctgen.verify import pinocchio_reference  # needs the pin wheel

    reference = pinocchio_reference.reference_for(spec, locks)
    frictionless = pinocchio_reference.without_friction(spec)
    folder, _ = cached_generation(frictionless)
    lib = host.load_library(folder, spec.name, QUANTITIES + DERIVATIVES + KINEMATICS)
    pinocchio = "Pinocchio"
    checks = {
        "M": Check("M", f"{pinocchio} crba", PINOCCHIO_TOLERANCE),
        "N": Check("N", f"{pinocchio} nonLinearEffects", PINOCCHIO_TOLERANCE),
        "G": Check("G", f"{pinocchio} computeGeneralizedGravity", PINOCCHIO_TOLERANCE),
        "id": Check("id", f"{pinocchio} rnea", PINOCCHIO_TOLERANCE),
        "fd": Check("fd", f"{pinocchio} aba", PINOCCHIO_TOLERANCE),
        "ct_pd": Check("ct_pd", f"{pinocchio} rnea(q, dq, ddqr + kv e' + kp e)", PINOCCHIO_TOLERANCE),
        "dN_dq": Check("dN_dq", f"{pinocchio} computeRNEADerivatives dtau_dq", PINOCCHIO_TOLERANCE),
        "dN_ddq": Check("dN_ddq", f"{pinocchio} computeRNEADerivatives dtau_dv", PINOCCHIO_TOLERANCE),
        "id_derivatives": Check("id_derivatives", f"{pinocchio} computeRNEADerivatives (dtau_dq, dtau_dv, M)",
                                PINOCCHIO_TOLERANCE),
        "fd_derivatives": Check("fd_derivatives", f"{pinocchio} computeABADerivatives (ddq_dq, ddq_dv, Minv)",
                                PINOCCHIO_TOLERANCE),
        "step": Check("step", f"RK4 (numpy) of {pinocchio} aba, h = {CHECK_STEP:g}, increment", STEP_TOLERANCE),
    }
    n = spec.nq
    rng = np.random.default_rng(seed + 1)
    for q, dq, qdd, tau in random_states(n, samples, seed):
        M_ref = reference.M(q)
        checks["M"].record(relative_error(lib["M"](q)[0], M_ref))
        checks["N"].record(relative_error(lib["N"](q, dq)[0], reference.N(q, dq)))
        checks["G"].record(relative_error(lib["G"](q)[0], reference.G(q)))
        checks["id"].record(relative_error(lib["id"](q, dq, qdd)[0], reference.id(q, dq, qdd)))
        checks["fd"].record(relative_error(lib["fd"](q, dq, tau)[0], reference.fd(q, dq, tau)))
        qr, dqr, ddqr = rng.uniform(-1, 1, (3, n))
        kp, kv = rng.uniform(10, 200, n), rng.uniform(5, 40, n)
        u = ddqr + kv * (dqr - dq) + kp * (qr - q)
        checks["ct_pd"].record(relative_error(lib["ct_pd"](q, dq, qr, dqr, ddqr, kp, kv)[0], reference.id(q, dq, u)))
        dN_dq, dN_ddq = reference.dN(q, dq)
        checks["dN_dq"].record(relative_error(lib["dN_dq"](q, dq)[0], dN_dq))
        checks["dN_ddq"].record(relative_error(lib["dN_ddq"](q, dq)[0], dN_ddq))
        checks["id_derivatives"].record(max(relative_error(value, ref) for value, ref in zip(
            lib["id_derivatives"](q, dq, qdd), reference.id_derivatives(q, dq, qdd))))
        checks["fd_derivatives"].record(max(relative_error(value, ref) for value, ref in zip(
            lib["fd_derivatives"](q, dq, tau), reference.fd_derivatives(q, dq, tau))))
        checks["step"].record(increment_error(lib, reference.fd, q, dq, tau))
    tip = spec.tip_frame
    references = {"pose": lambda q: reference.frame(tip, q, np.zeros(n))[:2],
                  "jacobian": lambda q: reference.frame(tip, q, np.zeros(n))[2],
                  "drift": lambda q, dq: reference.frame(tip, q, dq)[3], "M": reference.M, "N": reference.N,
                  "nq": n, "rows": task_rows_of(frictionless)}
    names = {"fk": f"{pinocchio} framesForwardKinematics ({tip})",
             "J": f"{pinocchio} getFrameJacobian LOCAL_WORLD_ALIGNED",
             "Jdot_dq": f"{pinocchio} getFrameClassicalAcceleration"}
    # the kinematics to EXACT_TOLERANCE (the 1e-12): products of a few transforms
    # each way, no solves, and ctgen's pi/2 snapping moves them by far less
    return validation_report(spec.name, samples, list(checks.values()),
                             kinematics_checks(lib, references, samples, seed, names))


#: MuJoCo's CRBA and RNE and the generated C are exact formulations in double precision
#: (the MIN_MASS/MIN_INERTIA floors of ctgen.codegen.mjcf add 1e-14 at most): rounding.
MUJOCO_TOLERANCE = EXACT_TOLERANCE
#: Forward dynamics is a linear solve on both sides, whose forward error grows with cond(M)
#: (1e4 on wrists with small inertias): the Pinocchio tolerance.
MUJOCO_SOLVE_TOLERANCE = PINOCCHIO_TOLERANCE


def validate_against_mujoco(spec: RobotSpec, samples: int = 200, seed: int = 1) -> Report:
    """M, N, G, id and fd of the generated C against MuJoCo's on the same arm: the
    exported MJCF of a chain spec, a URDF through MuJoCo's own parser
    (ctgen.simulate.mujoco_plant). Friction off on both sides (MuJoCo's frictionloss is a
    constraint, not ctgen's Fc sign(dq)); armature on both."""
    from ctgen.verify import pinocchio_reference

    arm = mujoco_plant.mujoco_arm(spec, 1e-3).without_friction()
    with_friction = any(j.viscous != 0 or j.coulomb != 0 for j in spec.joints)
    # an arm without friction keeps its own cache entry (the Panda's C is generated once)
    folder, _ = cached_generation(pinocchio_reference.without_friction(spec) if with_friction else spec)
    lib = host.load_library(folder, spec.name, ("M", "N", "G", "fd", "id"))
    checks = {
        "M": Check("M", "MuJoCo mj_fullM", MUJOCO_TOLERANCE),
        "N": Check("N", "MuJoCo qfrc_bias", MUJOCO_TOLERANCE),
        "G": Check("G", "MuJoCo qfrc_bias at dq = 0", MUJOCO_TOLERANCE),
        "id": Check("id", "MuJoCo mj_inverse", MUJOCO_TOLERANCE),
        "fd": Check("fd", "MuJoCo mj_forward qacc", MUJOCO_SOLVE_TOLERANCE),
    }
    zero = np.zeros(spec.nq)
    for q, dq, qdd, tau in random_states(spec.nq, samples, seed):
        M, bias = arm.terms(q, dq)
        checks["M"].record(relative_error(lib.M(q), M))
        checks["N"].record(relative_error(lib.N(q, dq), bias))
        checks["G"].record(relative_error(lib.G(q), arm.terms(q, zero)[1]))
        checks["id"].record(relative_error(lib.id(q, dq, qdd), arm.inverse(q, dq, qdd)))
        checks["fd"].record(relative_error(lib.fd(q, dq, tau), arm.forward(q, dq, tau)))
    return Report(spec.name, samples, list(checks.values()))
