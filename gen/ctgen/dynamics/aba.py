"""Dynamics, ABA: forward dynamics qdd = M^-1 (tau - N) by the articulated-body algorithm (SX or sympy).

Featherstone's ABA with every quantity in the frame of the joint that moves it, on the
joint-frame bodies of :mod:`ctgen.dynamics.newton_euler` (constant unit axes S_i):

    forward, base to tip:   v_i = X_i v_(i-1) + S_i dq_i,   c_i = v_i x S_i dq_i,
                            IA_i = I_i,   pA_i = v_i x* I_i v_i
    backward, tip to base:  U = IA_i S_i,  D = S_i^T U + armature,  u = tau_i - F_i - S_i^T pA_i,
                            IA_(i-1) += X^T (IA_i - U U^T / D) X,
                            pA_(i-1) += X^* (pA_i + (IA_i - U U^T / D) c_i + U u / D)
    forward, base to tip:   a' = X_i a_(i-1) + c_i (a_0 = -g),  qdd_i = (u - U^T a') / D,
                            a_i = a' + S_i qdd_i

An articulated inertia is kept as the blocks of its 6 x 6 matrix, (moment, force) =
[[A, B], [B^T, C]] (angular, linear motion), A and C symmetric with six entries formed,
and moved to the parent's frame by the formulas of :func:`to_parent`. It is O(n) but each joint
carries a general 6 x 6 inertia, so for the arms ctgen knows the LDL^T solve with the
CRBA's M and Newton-Euler's N is the smaller graph; :mod:`ctgen.dynamics.symbolic`
keeps whichever is smaller.
"""

from __future__ import annotations

from dataclasses import dataclass

from ctgen.dynamics.chain import Chain
from ctgen.dynamics.crba import is_signed_permutation, skew, symmetric, turned_inertia
from ctgen.dynamics.newton_euler import body_force, force_to_parent, joint_bodies, joint_placements


@dataclass(frozen=True)
class Articulated:
    """A spatial inertia as blocks: moment = A w + B v, force = B^T w + C v (A, C symmetric)."""

    A: object
    B: object
    C: object

    def times(self, moment_part, force_part) -> tuple:
        """The force (moment, force) of the motion (angular, linear)."""
        A, B, C = self.A, self.B, self.C
        return A @ moment_part + B @ force_part, B.T @ moment_part + C @ force_part


def _turned(fixed, motion, matrix):
    """R X R^T for R = fixed @ motion and any 3x3 X, factored as
    :func:`ctgen.dynamics.crba.turned_inertia` is."""
    if is_signed_permutation(fixed):
        return fixed @ (motion @ matrix @ motion.T) @ fixed.T
    rotation = fixed @ motion
    return rotation @ matrix @ rotation.T


def to_parent(algebra, inertia: Articulated, placement: tuple) -> Articulated:
    """An articulated inertia given in a child's joint frame, in its parent's frame.

    With R the child's axes in parent coordinates and p its origin: a parent motion
    (w, v) is (R^T w, R^T (v - p x w)) at the child, and a child force (n, f) is
    (R n + p x R f, R f) at the parent, so with A', B', C' the blocks turned by R,

        C'' = C',   B'' = B' + [p]x C',   A'' = A' - B' [p]x + [p]x B'^T - [p]x C' [p]x.
    """
    fixed, motion, offset = placement
    A = turned_inertia(algebra, fixed, motion, inertia.A)
    B = _turned(fixed, motion, inertia.B)
    C = turned_inertia(algebra, fixed, motion, inertia.C)
    p = skew(algebra, offset)
    B_shifted = B + p @ C
    # A'' = A' - B' [p]x + [p]x (B' + [p]x C')^T with [p]x^T = -[p]x: symmetric, six entries
    lower = p @ B_shifted.T
    A_shifted = symmetric(algebra, lambda i, j: A[i, j] - (B @ p)[i, j] + lower[i, j])
    return Articulated(A_shifted, B_shifted, C)


def _rigid(algebra, inertial) -> Articulated:
    """A body's spatial inertia at its frame's origin from its standard parameters."""
    m, h, inertia = inertial.mass, inertial.first_moment, inertial.inertia
    return Articulated(inertia, skew(algebra, h), algebra.eye(3) * m)


def _articulated(algebra, IA: Articulated, Un, Uf, D) -> Articulated:
    """IA - U U^T / D, what the parent sees through a joint of axis inertia D."""
    return Articulated(symmetric(algebra, lambda r, c: IA.A[r, c] - Un[r] * Un[c] / D),
                       IA.B - (Un @ Uf.T) / D,
                       symmetric(algebra, lambda r, c: IA.C[r, c] - Uf[r] * Uf[c] / D))


def _sum(a: Articulated, b: Articulated) -> Articulated:
    return Articulated(a.A + b.A, a.B + b.B, a.C + b.C)


def forward_dynamics(chain: Chain, algebra, tau):
    """qdd = M(q)^-1 (tau - N(q, dq)) by the ABA (module docstring), friction and armature
    included as in :func:`ctgen.dynamics.newton_euler.inverse_dynamics`.

    Parameters
    ----------
    chain : Chain
    algebra : ctgen.dynamics.algebra.CasadiAlgebra or SympyAlgebra
        Holds q and dq (shape (n, 1)).
    tau : shape (n, 1)
        Joint torques or forces (N m or N).

    Returns
    -------
    shape (n, 1), in the algebra (rad/s^2 or m/s^2)
    """
    n = chain.nq
    dq, cross, dot = algebra.dq, algebra.cross, algebra.dot
    bodies = joint_bodies(chain, algebra.constant)
    frames = joint_placements(algebra, chain, bodies)
    zero = algebra.zeros(3, 1)
    w, v = zero, zero
    bias_motion, inertias, bias_forces = [], [], []
    for i, body in enumerate(bodies):
        fixed, motion, offset = frames[i]
        E = (fixed @ motion).T
        s_dq = body.axis * dq[i]
        w_new, v_new = E @ w, E @ (v + cross(w, offset))
        if body.revolute:
            w_new = w_new + s_dq
            bias_motion.append((cross(w_new, s_dq), cross(v_new, s_dq)))
        else:
            v_new = v_new + s_dq
            bias_motion.append((zero, cross(w_new, s_dq)))
        w, v = w_new, v_new
        inertias.append(_rigid(algebra, body.inertial))
        bias_forces.append(list(body_force(body.inertial, algebra, w, v, zero, zero)))
    projections = [None] * n
    for i in reversed(range(n)):
        body, IA, (p_n, p_f) = bodies[i], inertias[i], bias_forces[i]
        U = IA.times(body.axis, zero) if body.revolute else IA.times(zero, body.axis)
        k = 0 if body.revolute else 1
        D = dot(body.axis, U[k]) + body.armature
        u = tau[i] - body.viscous * dq[i] - body.coulomb * algebra.sign(dq[i]) - dot(body.axis, (p_n, p_f)[k])
        projections[i] = (U, D, u)
        if i == 0:
            continue
        Un, Uf = U
        Ia = _articulated(algebra, IA, Un, Uf, D)
        c_n, c_f = bias_motion[i]
        f_n, f_f = Ia.times(c_n, c_f)
        gain = u / D
        pa_n, pa_f = p_n + f_n + Un * gain, p_f + f_f + Uf * gain
        fixed, motion, offset = frames[i]
        moment, force = force_to_parent(algebra, fixed @ motion, offset, pa_n, pa_f)
        inertias[i - 1] = _sum(inertias[i - 1], to_parent(algebra, Ia, frames[i]))
        bias_forces[i - 1][0] += moment
        bias_forces[i - 1][1] += force
    alpha, accel = zero, -algebra.constant(chain.gravity)
    qdd = [None] * n
    for i, body in enumerate(bodies):
        fixed, motion, offset = frames[i]
        E = (fixed @ motion).T
        c_n, c_f = bias_motion[i]
        alpha_new = E @ alpha + c_n
        accel_new = E @ (accel + cross(alpha, offset)) + c_f
        (Un, Uf), D, u = projections[i]
        qdd[i] = (u - dot(Un, alpha_new) - dot(Uf, accel_new)) / D
        if body.revolute:
            alpha_new = alpha_new + body.axis * qdd[i]
        else:
            accel_new = accel_new + body.axis * qdd[i]
        alpha, accel = alpha_new, accel_new
    return algebra.column(qdd)
