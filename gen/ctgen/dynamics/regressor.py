"""Dynamics, regressor: inverse dynamics as tau = Y(q, dq, ddq) theta, linear in the
standard parameters theta.

theta has 10 entries per moving body, in Pinocchio's order and frame,
``[m, m cx, m cy, m cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]``: mass, first moment and inertia
about the origin of the body frame, in that frame, the body frame being the frame of the
joint that moves it (fixed links merged into it, as the chain has them); then 3 per joint,
viscous friction, Coulomb friction and armature. Y is the Jacobian of recursive
Newton-Euler (:func:`ctgen.dynamics.newton_euler.inverse_dynamics`, run with theta as
symbols) with respect to theta, which is exact because the torque is linear in theta.
The same recursion runs in SX (code generation) or in sympy (small arms, where the base
parameters get exact symbolic coefficients, :mod:`ctgen.dynamics.base_parameters`).

The Slotine-Li regressor Yr(q, dq, dqr, ddqr) (:func:`slotine_li_regressor_sx`) has the
same columns: Yr theta = M(q) ddqr + C(q, dq) dqr + G(q) + F(dq), with C the Christoffel
Coriolis matrix of :func:`ctgen.dynamics.newton_euler.coriolis_matrix` (dM/dt - 2C skew),
which the adaptive laws need (Slotine and Li 1987; the law itself computes Yr theta and
Yr^T s by the one-pass recursion of :mod:`ctgen.dynamics.slotine_li`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import sympy as sp

from ctgen.dynamics.algebra import CasadiAlgebra, SympyAlgebra
from ctgen.dynamics.chain import Chain
from ctgen.dynamics.newton_euler import Standard, inverse_dynamics, joint_frame_standard

#: A body's standard parameters, in Pinocchio's order (``Inertia.toDynamicParameters``).
BODY_FIELDS = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
#: A joint's parameters: viscous friction, Coulomb friction, armature.
JOINT_FIELDS = ("fv", "fc", "Ia")
#: What each field is, with units, for headers and docs.
FIELD_MEANINGS = {
    "m": "mass (kg)", "mx": "m cx, first moment (kg m)", "my": "m cy (kg m)", "mz": "m cz (kg m)",
    "Ixx": "inertia about the body frame origin (kg m^2)", "Ixy": "(kg m^2)", "Iyy": "(kg m^2)",
    "Ixz": "(kg m^2)", "Iyz": "(kg m^2)", "Izz": "(kg m^2)",
    "fv": "viscous friction (N m s/rad or N s/m)", "fc": "Coulomb friction (N m or N)",
    "Ia": "armature, reflected rotor inertia (kg m^2 or kg)",
}
#: Entries (row, column) of the 3x3 inertia for BODY_FIELDS[4:].
INERTIA_ENTRIES = ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2))


#: The power k of the length in each field's unit, kg m^k (times 1/s^j for fv and fc): the
#: adaptive computed torque's default Gamma scales by it (runtime_c/ctgen_defaults.h).
LENGTH_POWERS = dict(zip(BODY_FIELDS + JOINT_FIELDS, (0, 1, 1, 1, 2, 2, 2, 2, 2, 2, 2, 2, 2)))


def length_powers(n: int) -> tuple[int, ...]:
    """The power k of the length in the unit of each of the 13 n standard parameters,
    :func:`standard_names` order."""
    return tuple(LENGTH_POWERS[field] for field in BODY_FIELDS) * n + tuple(LENGTH_POWERS[f] for f in JOINT_FIELDS) * n


def standard_count(n: int) -> int:
    """Number of standard parameters of an n-joint chain: 10 n + 3 n."""
    return (len(BODY_FIELDS) + len(JOINT_FIELDS)) * n


def standard_names(n: int) -> tuple[str, ...]:
    """``m1, mx1, ..., Izz1, ..., Izzn, fv1, fc1, Ia1, ..., Ian``: theta's entries, in order."""
    bodies = [f"{field}{i + 1}" for i in range(n) for field in BODY_FIELDS]
    return tuple(bodies + [f"{field}{i + 1}" for i in range(n) for field in JOINT_FIELDS])


def column_meaning(name: str) -> str:
    """What the standard parameter ``name`` (from :func:`standard_names`) is."""
    return FIELD_MEANINGS[name.rstrip("0123456789")]


def standard_bodies(theta, n: int, algebra) -> list:
    """theta (13 n entries, :func:`standard_names` order, in the algebra) as the recursive
    algorithms' ``standard`` argument: per joint (Standard, viscous, coulomb, armature)."""
    width = len(BODY_FIELDS)
    out = []
    for i in range(n):
        p = [theta[width * i + k] for k in range(width)]
        inertia = algebra.zeros(3, 3)
        for value, (r, c) in zip(p[4:], INERTIA_ENTRIES):
            inertia[r, c] = value
            inertia[c, r] = value
        joint = [theta[width * n + len(JOINT_FIELDS) * i + k] for k in range(len(JOINT_FIELDS))]
        out.append((Standard(p[0], algebra.column(p[1:4]), inertia), *joint))
    return out


def regressor_sx(chain: Chain, algebra: CasadiAlgebra, ddq: ca.SX) -> ca.SX:
    """Y(q, dq, ddq) in SX, shape (n, 13 n): the Jacobian of Newton-Euler in theta.

    Parameters
    ----------
    chain : Chain
    algebra : CasadiAlgebra
        Holds q, dq and lowers the kinematic constants (numbers or entries of p).
    ddq : casadi.SX, shape (n, 1)
    """
    theta = ca.SX.sym("theta", standard_count(chain.nq))
    tau = inverse_dynamics(chain, algebra, ddq, standard=standard_bodies(theta, chain.nq, algebra))
    return ca.jacobian(tau, theta)


def slotine_li_torque(chain: Chain, algebra: CasadiAlgebra, dqr: ca.SX, ddqr: ca.SX, theta: ca.SX) -> ca.SX:
    """Yr(q, dq, dqr, ddqr) theta in SX, shape (n, 1), for any theta (13 n entries, in
    :func:`standard_names` order, numbers or symbols), without forming Yr: M ddqr + G by
    Newton-Euler at rest, C dqr as the directional derivative (1/2) dV/d(dq) . dqr of the
    velocity terms V = C(q, dq) dq, F(dq) the friction at the measured velocity (see
    :func:`slotine_li_regressor_sx`). Linear in theta, so Yr^T s is its gradient in theta;
    the adaptive law builds both in one recursion instead
    (:func:`ctgen.dynamics.slotine_li.slotine_li_terms`, 3415 SX instructions against 1982
    on the Panda), tested against this construction."""
    n = chain.nq
    standard = standard_bodies(theta, n, algebra)
    at_rest = inverse_dynamics(chain, algebra, ddqr, standard=standard, moving=False)
    velocity = inverse_dynamics(chain, algebra, ca.SX.zeros(n, 1), gravity=False, friction=False, standard=standard)
    coriolis = ca.jtimes(velocity, algebra.dq, dqr) / 2
    dq = algebra.dq
    friction = ca.vertcat(*(viscous * dq[i] + coulomb * algebra.sign(dq[i])
                            for i, (_, viscous, coulomb, _) in enumerate(standard)))
    return at_rest + coriolis + friction


def slotine_li_regressor_sx(chain: Chain, algebra: CasadiAlgebra, dqr: ca.SX, ddqr: ca.SX) -> ca.SX:
    """Yr(q, dq, dqr, ddqr) in SX, shape (n, 13 n), the columns of :func:`regressor_sx`:
    Yr theta = M(q) ddqr + C(q, dq) dqr + G(q) + F(dq).

    M ddqr + G (the armature in M) is Newton-Euler at rest with acceleration ddqr; C dqr is
    the directional derivative (1/2) dV/d(dq) . dqr of the velocity terms V = C(q, dq) dq,
    the generated C's own construction, so the two agree to rounding and dM/dt - 2C stays
    skew; F(dq) = fv dq + fc sign(dq) is the joint's friction at the measured velocity.

    Parameters
    ----------
    chain : Chain
    algebra : CasadiAlgebra
        Holds q, dq.
    dqr, ddqr : casadi.SX, shape (n, 1)
        Reference velocity and acceleration (the law's dqr + Lambda e, ddqr + Lambda de).
    """
    theta = ca.SX.sym("theta", standard_count(chain.nq))
    return ca.jacobian(slotine_li_torque(chain, algebra, dqr, ddqr, theta), theta)


def regressor_sympy(chain: Chain, algebra: SympyAlgebra, ddq: sp.Matrix) -> sp.Matrix:
    """Y(q, dq, ddq) in sympy, shape (n, 13 n), exact in the spec's parameter symbols."""
    theta = sp.Matrix(sp.symbols(f"_theta0:{standard_count(chain.nq)}", real=True))
    tau = inverse_dynamics(chain, algebra, ddq, standard=standard_bodies(theta, chain.nq, algebra))
    return tau.jacobian(theta)


def standard_parameters(chain: Chain) -> list[sp.Expr]:
    """The chain's own theta (sympy, in the spec's parameter symbols), in order.

    The parallel-axis theorem moves each inertia from the centre of mass to the joint
    frame's origin: Io = Ic + m (|c|^2 I - c c^T).
    """
    bodies, joints = [], []
    for i, (joint, link) in enumerate(zip(chain.joints, chain.links)):
        mass, first_moment, origin = joint_frame_standard(joint, link)
        bodies += [mass, *first_moment, *(origin[r, c] for r, c in INERTIA_ENTRIES)]
        joints += [chain.viscous[i], chain.coulomb[i], chain.armature[i]]
    return [sp.sympify(e) for e in bodies + joints]


def standard_values(chain: Chain, values: dict) -> np.ndarray:
    """theta in numbers: :func:`standard_parameters` with ``values`` ({symbol: number}) put in."""
    return np.array([float(sp.sympify(e).subs(values)) for e in standard_parameters(chain)])


def body_inertial(theta: np.ndarray, body: int) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass and inertia about it (joint frame) of body ``body`` (0-based)
    from the standard parameters; the inverse of :func:`standard_parameters` for one body."""
    p = theta[len(BODY_FIELDS) * body:len(BODY_FIELDS) * (body + 1)]
    mass, first = p[0], np.asarray(p[1:4], float)
    origin = np.zeros((3, 3))
    for value, (r, c) in zip(p[4:], INERTIA_ENTRIES):
        origin[r, c] = origin[c, r] = value
    com = first / mass if mass > 0 else np.zeros(3)
    centroidal = origin - mass * (com @ com * np.eye(3) - np.outer(com, com))
    return float(mass), com, centroidal
