"""Dynamics, Newton-Euler: recursive Newton-Euler inverse dynamics built symbolically in CasADi SX.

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
``ctgen.analysis.rnea`` uses the classical base-frame form instead, so the two share no code.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import sympy as sp

from ctgen.dynamics.chain import Chain


@dataclass(frozen=True)
class _Body:
    """Constants of joint i in SX: pose of its frame before the motion, axis, inertia."""

    revolute: bool
    fixed: ca.SX  # (4, 4): joint-i frame before its motion, in the joint-(i-1) frame
    axis: ca.SX  # (3,): unit axis, joint-i coordinates
    mass: ca.SX
    com: ca.SX  # (3,): joint-i coordinates
    inertia: ca.SX  # (3, 3): about the com, joint-i axes
    viscous: ca.SX
    coulomb: ca.SX
    armature: ca.SX


def _bodies(chain: Chain, constant) -> list[_Body]:
    """Re-express the chain in joint frames: T_(i-1),i = B_(i-1) A_i Motion_i(q_i)."""
    bodies = []
    previous_after = sp.eye(4)
    for i, (joint, link) in enumerate(zip(chain.joints, chain.links)):
        fixed = previous_after * joint.before
        # the link's data are given in the link frame, B_i after the motion
        r_b, p_b = joint.after[:3, :3], joint.after[:3, 3]
        com = r_b * link.com + p_b
        inertia = r_b * link.inertia * r_b.T
        bodies.append(_Body(
            revolute=joint.kind == "revolute",
            fixed=constant(fixed), axis=constant(joint.axis),
            mass=constant(link.mass), com=constant(com), inertia=constant(inertia),
            viscous=constant(chain.viscous[i]), coulomb=constant(chain.coulomb[i]),
            armature=constant(chain.armature[i]),
        ))
        previous_after = joint.after
    return bodies


def _body_force(body: _Body, w: ca.SX, v: ca.SX, alpha: ca.SX, accel: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Spatial force f = I a + v x* I v at the frame origin, as (moment, force).

    Computed through the centre of mass, which takes about ten fewer operations per body
    than the spatial-inertia products: the classical acceleration of the origin is
    accel + w x v, that of the centre of mass adds alpha x c + w x (w x c); then
    force = m a_c and moment = Ic alpha + w x Ic w + c x force (Euler's equations).
    """
    c = body.com
    a_com = accel + ca.cross(w, v) + ca.cross(alpha, c) + ca.cross(w, ca.cross(w, c))
    force = body.mass * a_com
    moment = ca.mtimes(body.inertia, alpha) + ca.cross(w, ca.mtimes(body.inertia, w)) + ca.cross(c, force)
    return moment, force


def inverse_dynamics(chain: Chain, algebra, qdd: ca.SX, gravity: bool = True, friction: bool = True) -> ca.SX:
    """tau = M(q) qdd + V(q, dq) + F(dq) + G(q) by the recursive Newton-Euler algorithm.

    Parameters
    ----------
    chain : Chain
    algebra : ctgen.dynamics.algebra.CasadiAlgebra
        Holds q and dq (SX, shape (n, 1)) and lowers the chain's constants and motions.
    qdd : casadi.SX, shape (n, 1)
        Joint accelerations, or an SX expression such as ddq_r + Kv edot + Kp e.
    gravity, friction : bool
        Include G(q), and F(dq) with the armature term.

    Returns
    -------
    casadi.SX, shape (n, 1)
    """
    constant, q, dq = algebra.constant, algebra.q, algebra.dq
    bodies = _bodies(chain, constant)
    n = chain.nq
    zero = ca.SX.zeros(3, 1)
    w, v, alpha = zero, zero, zero
    accel = -constant(chain.gravity) if gravity else zero
    frames, forces = [], []
    for i, (body, joint) in enumerate(zip(bodies, chain.joints)):
        pose = ca.mtimes(body.fixed, algebra.motion(joint, q[i]))
        offset = pose[:3, 3]
        E = pose[:3, :3].T  # coordinates of the previous joint frame -> this one
        s_dq = body.axis * dq[i]
        w_new = ca.mtimes(E, w)
        v_new = ca.mtimes(E, v + ca.cross(w, offset))
        alpha_new = ca.mtimes(E, alpha)
        accel_new = ca.mtimes(E, accel + ca.cross(alpha, offset))
        if body.revolute:
            w_new = w_new + s_dq
            alpha_new = alpha_new + body.axis * qdd[i] + ca.cross(w_new, s_dq)
            accel_new = accel_new + ca.cross(v_new, s_dq)
        else:
            v_new = v_new + s_dq
            accel_new = accel_new + body.axis * qdd[i] + ca.cross(w_new, s_dq)
        w, v, alpha, accel = w_new, v_new, alpha_new, accel_new
        forces.append(list(_body_force(body, w, v, alpha, accel)))
        frames.append((E, offset))
    tau = [None] * n
    for i in reversed(range(n)):
        body = bodies[i]
        moment, force = forces[i]
        tau[i] = ca.dot(body.axis, moment if body.revolute else force)
        if friction:
            tau[i] += body.armature * qdd[i] + body.viscous * dq[i] + body.coulomb * ca.sign(dq[i])
        if i > 0:
            E, offset = frames[i]
            force_parent = ca.mtimes(E.T, force)
            forces[i - 1][0] += ca.mtimes(E.T, moment) + ca.cross(offset, force_parent)
            forces[i - 1][1] += force_parent
    return ca.vertcat(*tau)


def coriolis_matrix(chain: Chain, algebra) -> ca.SX:
    """The Christoffel Coriolis matrix as C = 1/2 dV/d(dq), V = RNEA(q, dq, 0) without gravity.

    V_k = sum_ij c_ijk dq_i dq_j with Christoffel symbols c_ijk symmetric in i and j, so
    dV_k/d(dq_l) = 2 sum_i c_ilk dq_i = 2 C_kl exactly: AD of the O(n) recursion costs
    O(n^2), where the symbolic sums over derivatives of M cost O(n^3) (Panda: 22000 SX
    instructions against a few thousand).
    """
    V = inverse_dynamics(chain, algebra, ca.SX.zeros(chain.nq, 1), gravity=False, friction=False)
    return ca.jacobian(V, algebra.dq) / 2
