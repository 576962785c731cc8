"""Dynamics, Newton-Euler: recursive Newton-Euler inverse dynamics built symbolically (SX or sympy).

The second formulation of the dynamics (the first is Lagrange's, in ``ctgen.dynamics.lagrange``), and
the one the textbook recommends for evaluating computed torque: tau = RNEA(q, dq, a) with
a = ddq_r + Kv edot + Kp e in place of the acceleration. Featherstone's algorithm in
spatial vectors, every quantity in the frame of the joint that moves it, so that each
motion subspace is a constant unit axis and the SX graph stays O(n):

    forward, base to tip:  v_i = X_i v_(i-1) + S_i dq_i
                           a_i = X_i a_(i-1) + S_i ddq_i + v_i x S_i dq_i   (a_0 = -g)
                           f_i = I_i a_i + v_i x* I_i v_i
    backward, tip to base: tau_i = S_i^T f_i,   f_(i-1) += X_i^* f_i

A spatial motion (w, v) is the angular velocity and the velocity of the frame's origin;
a spatial force (n, f) is the moment about the origin and the force. The numpy reference
``ctgen.verify.numeric_reference`` uses the classical base-frame form instead, so the two share no code.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import sympy as sp

from ctgen.common.geometry import split_axis_rotation
from ctgen.dynamics.chain import Chain


@dataclass(frozen=True)
class Standard:
    """A body's standard (linear) inertial parameters, joint-frame coordinates.

    The form in which inverse dynamics is linear (the regressor's columns,
    :mod:`ctgen.dynamics.regressor`).

    Attributes
    ----------
    mass : scalar
        kg.
    first_moment : shape (3, 1)
        m c, mass times centre of mass (kg m).
    inertia : shape (3, 3)
        Inertia about the joint frame's origin (kg m^2).
    """

    mass: object
    first_moment: object
    inertia: object


@dataclass(frozen=True)
class JointBody:
    """Constants of joint i in the algebra: pose of its frame before the motion, axis,
    inertial data, the joint's friction and armature, and the angle its motion starts
    from (the part of a fixed rotation about the joint's own axis,
    :func:`ctgen.common.geometry.split_axis_rotation`; 0 for most joints)."""

    revolute: bool
    fixed: object  # (4, 4): joint-i frame before its motion, in the joint-(i-1) frame
    axis: object  # (3, 1): unit axis, joint-i coordinates
    inertial: Standard
    viscous: object
    coulomb: object
    armature: object
    angle_offset: float = 0.0


def joint_angle(body: JointBody, q_i):
    """The angle of joint i's motion: q_i, plus the fixed turn about its axis folded in."""
    return q_i + body.angle_offset if body.angle_offset else q_i


def joint_frame_inertial(joint, link) -> tuple[sp.Expr, sp.Matrix, sp.Matrix]:
    """A link's mass, centre of mass and inertia about it in the frame of the joint that
    moves it (sympy): the link's data are given in the link frame, B_i after the motion.

    Returns
    -------
    mass : sympy.Expr
    com : sympy.Matrix, shape (3, 1)
    inertia : sympy.Matrix, shape (3, 3)
    """
    r_b, p_b = joint.after[:3, :3], joint.after[:3, 3]
    return link.mass, r_b * link.com + p_b, r_b * link.inertia * r_b.T


def joint_frame_standard(joint, link) -> tuple[sp.Expr, sp.Matrix, sp.Matrix]:
    """A link's standard parameters in the frame of the joint that moves it (sympy): mass,
    first moment h = m c and, by the parallel-axis theorem, the inertia about the frame's
    origin Io = Ic + m (|c|^2 I - c c^T).

    Returns
    -------
    mass : sympy.Expr
    first_moment : sympy.Matrix, shape (3, 1)
    inertia : sympy.Matrix, shape (3, 3)
    """
    mass, com, inertia = joint_frame_inertial(joint, link)
    return mass, mass * com, inertia + mass * (com.dot(com) * sp.eye(3) - com * com.T)


def joint_bodies(chain: Chain, constant, standard: list | None = None) -> list[JointBody]:
    """Re-express the chain in joint frames: T_(i-1),i = B_(i-1) A_i Motion_i(q_i), each
    body's inertial data as its standard parameters in its joint's frame (folded in sympy
    before lowering, so that numbers stay numbers: :func:`joint_frame_standard`). A fixed
    rotation that is a signed permutation times a turn about the joint's own axis is kept
    as the permutation, the turn moved into the joint's angle (``angle_offset``).

    ``standard``, if given, replaces the chain's inertial data and joint coefficients:
    per joint (Standard, viscous, coulomb, armature), already in the algebra.
    """
    bodies = []
    previous_after = sp.eye(4)
    for i, (joint, link) in enumerate(zip(chain.joints, chain.links)):
        fixed = previous_after * joint.before
        split = split_axis_rotation(fixed[:3, :3], joint.axis) if joint.kind == "revolute" else None
        angle_offset = 0.0
        if split is not None:
            fixed = fixed.copy()
            fixed[:3, :3], angle_offset = split
        if standard is None:
            inertial = Standard(*(constant(value) for value in joint_frame_standard(joint, link)))
            coefficients = [constant(c) for c in (chain.viscous[i], chain.coulomb[i], chain.armature[i])]
        else:
            inertial, *coefficients = standard[i]
        bodies.append(JointBody(joint.kind == "revolute", constant(fixed), constant(joint.axis), inertial,
                                *coefficients, angle_offset))
        previous_after = joint.after
    return bodies


def joint_placement(algebra, body: JointBody, joint, q_i) -> tuple:
    """Where joint i's frame is in joint (i-1)'s: (fixed rotation, motion rotation, offset),
    the frame's axes in parent coordinates being fixed @ motion. Kept as two factors so that
    products with them can be taken one at a time: the fixed one is a constant, often a
    signed permutation that folds away, the motion one a rotation about a unit axis."""
    motion = algebra.motion(joint, joint_angle(body, q_i))
    return body.fixed[:3, :3], motion[:3, :3], (body.fixed @ motion)[:3, 3]


def joint_placements(algebra, chain: Chain, bodies: list) -> list[tuple]:
    """:func:`joint_placement` of every joint of ``chain`` at the algebra's q, base to tip."""
    return [joint_placement(algebra, body, joint, algebra.q[i]) for i, (body, joint) in enumerate(zip(bodies, chain.joints))]


def force_to_parent(algebra, rotation, offset, moment, force) -> tuple:
    """A spatial force of a child's frame (moment about its origin, force; child
    coordinates) in its parent's frame: (R n + p x R f, R f), with R the child's axes in
    parent coordinates and p its origin. The step up the tree that RNEA, CRBA and ABA share."""
    force_parent = rotation @ force
    return rotation @ moment + algebra.cross(offset, force_parent), force_parent


def body_force(inertial: Standard, algebra, w, v, alpha, accel) -> tuple:
    """Spatial force f = I a + v x* I v at the frame origin, as (moment, force).

    With h = m c and Io the inertia about the origin (linear in them) and the classical
    acceleration of the origin a_o = accel + w x v: force = m a_o + alpha x h + w x (w x h),
    moment = Io alpha + w x Io w + h x a_o. With the parameters folded in sympy this is
    about as small as the same through the centre of mass (Euler's equations with c and
    Ic), and smaller on the arms with most joints (N in SX instructions, standard against
    centroidal: Panda 964 / 1035, puma560 545 / 554, UR5 513 / 518, stanford 515 / 509),
    and it is the form the CRBA, the ABA and the regressor share.
    """
    cross = algebra.cross
    a_origin = accel + cross(w, v)
    h, inertia = inertial.first_moment, inertial.inertia
    force = inertial.mass * a_origin + cross(alpha, h) + cross(w, cross(w, h))
    moment = inertia @ alpha + cross(w, inertia @ w) + cross(h, a_origin)
    return moment, force


def inverse_dynamics(chain: Chain, algebra, qdd, gravity: bool = True, friction: bool = True,
                     standard: list | None = None, moving: bool = True):
    """tau = M(q) qdd + V(q, dq) + F(dq) + G(q) by the recursive Newton-Euler algorithm.

    Parameters
    ----------
    chain : Chain
    algebra : ctgen.dynamics.algebra.CasadiAlgebra or SympyAlgebra
        Holds q and dq (shape (n, 1)) and lowers the chain's constants and motions.
    qdd : shape (n, 1)
        Joint accelerations, or an expression such as ddq_r + Kv edot + Kp e.
    gravity, friction : bool
        Include G(q), and F(dq) with the armature term.
    standard : list of (Standard, viscous, coulomb, armature), optional
        Inertial parameters and joint coefficients to use instead of the chain's (for
        the regressor: symbols).
    moving : bool
        False: at rest (dq = 0), the velocity terms never formed.

    Returns
    -------
    shape (n, 1), in the algebra
    """
    constant, q = algebra.constant, algebra.q
    n = chain.nq
    dq = algebra.dq if moving else algebra.zeros(n, 1)
    bodies = joint_bodies(chain, constant, standard)
    cross = algebra.cross
    zero = algebra.zeros(3, 1)
    w, v, alpha = zero, zero, zero
    accel = -constant(chain.gravity) if gravity else zero
    frames, forces = [], []
    for i, (body, joint) in enumerate(zip(bodies, chain.joints)):
        pose = body.fixed @ algebra.motion(joint, joint_angle(body, q[i]))
        offset = pose[:3, 3]
        E = pose[:3, :3].T  # coordinates of the previous joint frame -> this one
        s_dq = body.axis * dq[i]
        w_new = E @ w
        v_new = E @ (v + cross(w, offset))
        alpha_new = E @ alpha
        accel_new = E @ (accel + cross(alpha, offset))
        if body.revolute:
            w_new = w_new + s_dq
            alpha_new = alpha_new + body.axis * qdd[i] + cross(w_new, s_dq)
            accel_new = accel_new + cross(v_new, s_dq)
        else:
            v_new = v_new + s_dq
            accel_new = accel_new + body.axis * qdd[i] + cross(w_new, s_dq)
        w, v, alpha, accel = w_new, v_new, alpha_new, accel_new
        forces.append(list(body_force(body.inertial, algebra, w, v, alpha, accel)))
        frames.append((E, offset))
    tau = [None] * n
    for i in reversed(range(n)):
        body = bodies[i]
        moment, force = forces[i]
        tau[i] = algebra.dot(body.axis, moment if body.revolute else force)
        if friction:
            tau[i] += body.armature * qdd[i] + body.viscous * dq[i] + body.coulomb * algebra.sign(dq[i])
        if i > 0:
            E, offset = frames[i]
            moment_parent, force_parent = force_to_parent(algebra, E.T, offset, moment, force)
            forces[i - 1][0] += moment_parent
            forces[i - 1][1] += force_parent
    return algebra.column(tau)


def coriolis_matrix(chain: Chain, algebra, standard: list | None = None) -> ca.SX:
    """The Christoffel Coriolis matrix as C = 1/2 dV/d(dq), V = RNEA(q, dq, 0) without gravity.

    V_k = sum_ij c_ijk dq_i dq_j with Christoffel symbols c_ijk symmetric in i and j, so
    dV_k/d(dq_l) = 2 sum_i c_ilk dq_i = 2 C_kl exactly: AD of the O(n) recursion costs
    O(n^2), where the symbolic sums over derivatives of M cost O(n^3) (Panda: 22000 SX
    instructions against a few thousand). ``standard`` as in :func:`inverse_dynamics`.
    """
    V = inverse_dynamics(chain, algebra, ca.SX.zeros(chain.nq, 1), gravity=False, friction=False,
                         standard=standard)
    return ca.jacobian(V, algebra.dq) / 2


def gravity_terms(chain: Chain, algebra, standard: list | None = None):
    """G(q) = RNEA(q, 0, 0) without friction: the torque that holds the arm still.
    ``standard`` as in :func:`inverse_dynamics`."""
    return inverse_dynamics(chain, algebra, algebra.zeros(chain.nq, 1), friction=False, moving=False,
                            standard=standard)
