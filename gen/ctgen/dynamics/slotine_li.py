"""Dynamics, Slotine-Li: the adaptive law's torque Yr theta and rate Yr^T s in one O(n) pass.

Slotine and Li's law (1987) needs, at the estimate theta and s = dqr - dq,

    tau_r = Yr(q, dq, dqr, ddqr) theta = M(q) ddqr + C(q, dq) dqr + G(q) + F(dq)
    y     = Yr^T s

with C the Christoffel Coriolis matrix. :func:`ctgen.dynamics.regressor.slotine_li_torque`
builds tau_r from two Newton-Euler passes and an AD directional derivative, and y is then
the reverse-mode gradient of s^T tau_r in theta (Panda: 3415 SX instructions for the whole
law); :func:`slotine_li_terms` builds both in one forward and one backward recursion, y
in closed form body by body, nothing differentiated (Panda: 1982; ``ct_pd`` 933).

Christoffel's C dqr is the symmetric bilinear form Gamma(dq, dqr) whose diagonal is the
velocity terms V(dq) = C(q, dq) dq (V is quadratic in dq, and the repository's C is
(1/2) dV/d(dq), which is exactly that form). By polarisation Gamma(dq, dqr) = V(p) - V(s/2)
with p = dq + s/2, and V of a velocity is Newton-Euler's velocity part. So, in each body's
frame (spatial vectors, Featherstone's notation; X_i the motion transform from the
parent, S_i the joint's axis, I_i the body's spatial inertia):

    v_i = X_i v_(i-1) + S_i (dq_i + s_i / 2)        the motion for joint rates p
    u_i = X_i u_(i-1) + S_i s_i                     the motion for joint rates s (u = J s)
    a_i = X_i a_(i-1) + S_i ddqr_i + v_i x S_i (dq_i + s_i / 2) - (u_i / 4) x S_i s_i
                                                    (a_0 = -g)
    f_i = I_i a_i + v_i x* I_i v_i - (u_i / 4) x* I_i u_i
    tau_r,i = S_i^T sum_(j >= i) X_j^* f_j + Ia_i ddqr_i + fv_i dq_i + fc_i sign(dq_i)

With v_i = (w, v), u_i = (wu, vu), a_i = (alpha, beta), and body i's mass m, first moment h and
inertia Io about its origin, f_i is written through 3x3 matrices of the motion alone:

    a_o = beta + w x v - (wu / 4) x vu      (the polarised acceleration of the origin)
    P   = w w^T - (wu / 4) wu^T             (symmetric)
    K   = [alpha]x + P - tr(P) 1
    f_i = (Io alpha + Euler(Io, P) + h x a_o,   m a_o + K h)

where Euler(Io, P) = w x Io w - (wu / 2) x Io (wu / 2), linear in P (:func:`_euler`). This
is smaller than the usual crosses: K h replaces alpha x h + w x (w x h) and its u-twin,
Euler three inertia products and two crosses, and K's off-diagonal entries are the very
sums Euler needs (Panda, whole law: 1982 SX instructions, against 2376 with the crosses).

f_i = A_i theta_i is linear in the body's ten parameters and s^T tau_r = sum_i u_i^T f_i +
the joint terms (u_i = J_i s), so body i's block of y is A_i^T u_i, the transposed map,
from the same a_o, P and K:

    mass:          vu . a_o
    first moment:  a_o x wu + K^T vu
    inertia:       Io alpha's and Euler's coefficients against wu (:func:`_inertia_rates`)

and the joint entries are s_j dq_j (fv), s_j sign(dq_j) (fc) and s_j ddqr_j (armature).
One pass thus gives both outputs, the rate's kinematics shared with the torque's, nothing
differentiated and no term formed that AD would have to cancel.
"""

from __future__ import annotations

from ctgen.dynamics.chain import Chain
from ctgen.dynamics.newton_euler import force_to_parent, joint_angle, joint_bodies
from ctgen.dynamics.regressor import standard_bodies


def _motion_to_child(E, offset, cross, angular, linear) -> tuple:
    """A spatial motion of the parent's frame (angular, linear at its origin; parent
    coordinates) in the child's frame, whose origin is ``offset`` and whose coordinates are
    E times the parent's."""
    return E @ angular, E @ (linear + cross(angular, offset))


class _MotionMatrices:
    """The motion-only 3x3 quantities of one body: P = w w^T - w4 wu^T (w4 = wu / 4) by its
    entries, the off-diagonal entries of K = [alpha]x + P - tr(P) 1 (``kxy`` is K[0, 1],
    ...), tr(P) - P_rr (``trace_x``, ... : minus K's diagonal) and the differences of P's
    diagonal that E needs (``dyz`` = P_yy - P_zz, ...)."""

    def __init__(self, w, wu, w4, alpha):
        def p(r, c):
            return w[r] * w[c] - w4[r] * wu[c]

        self.xy, self.xz, self.yz = p(0, 1), p(0, 2), p(1, 2)
        xx, yy, zz = p(0, 0), p(1, 1), p(2, 2)
        self.kxy, self.kyx = self.xy - alpha[2], self.xy + alpha[2]
        self.kxz, self.kzx = self.xz + alpha[1], self.xz - alpha[1]
        self.kyz, self.kzy = self.yz - alpha[0], self.yz + alpha[0]
        self.trace_x, self.trace_y, self.trace_z = yy + zz, xx + zz, xx + yy
        self.dyz, self.dzx, self.dxy = yy - zz, zz - xx, xx - yy

    def k_times(self, x) -> list:
        """K x."""
        return [self.kxy * x[1] + self.kxz * x[2] - self.trace_x * x[0],
                self.kyx * x[0] + self.kyz * x[2] - self.trace_y * x[1],
                self.kzx * x[0] + self.kzy * x[1] - self.trace_z * x[2]]

    def k_transpose_times(self, x) -> list:
        """K^T x."""
        return [self.kyx * x[1] + self.kzx * x[2] - self.trace_x * x[0],
                self.kxy * x[0] + self.kzy * x[2] - self.trace_y * x[1],
                self.kxz * x[0] + self.kyz * x[1] - self.trace_z * x[2]]


def _euler(inertia, alpha, k: _MotionMatrices) -> list:
    """Io alpha + w x Io w - (wu / 2) x Io (wu / 2), linear in Io and in P (the classical
    Euler regressor with w w^T replaced by P), as three rows: Io alpha's diagonal term,
    then the couplings, alpha's off-axis entries folded into K's off-diagonal ones."""
    xx, xy, yy = inertia[0, 0], inertia[0, 1], inertia[1, 1]
    xz, yz, zz = inertia[0, 2], inertia[1, 2], inertia[2, 2]
    return [xx * alpha[0] + xz * k.kyx + yz * k.dyz + (zz - yy) * k.yz - xy * k.kzx,
            yy * alpha[1] + xy * k.kzy + xz * k.dzx + (xx - zz) * k.xz - yz * k.kxy,
            zz * alpha[2] + yz * k.kxz + xy * k.dxy + (yy - xx) * k.xy - xz * k.kyz]


def _inertia_rates(wu, alpha, k: _MotionMatrices) -> list:
    """wu^T d(:func:`_euler`)/d(Io): the six inertia entries' rates, in
    :data:`ctgen.dynamics.regressor.INERTIA_ENTRIES` order (Ixx, Ixy, Iyy, Ixz, Iyz, Izz);
    the diagonal ones share their three products of wu with P."""
    yz_x, xz_y, xy_z = wu[0] * k.yz, wu[1] * k.xz, wu[2] * k.xy
    return [wu[0] * alpha[0] + xz_y - xy_z,
            wu[1] * k.kzy + wu[2] * k.dxy - wu[0] * k.kzx,
            wu[1] * alpha[1] + xy_z - yz_x,
            wu[0] * k.kyx + wu[1] * k.dzx - wu[2] * k.kyz,
            wu[0] * k.dyz + wu[2] * k.kxz - wu[1] * k.kxy,
            wu[2] * alpha[2] + yz_x - xz_y]


def slotine_li_terms(chain: Chain, algebra, s, ddqr, theta) -> tuple:
    """Yr(q, dq, dq + s, ddqr) theta and Yr^T s, by one recursion (module docstring).

    Parameters
    ----------
    chain : Chain
    algebra : CasadiAlgebra or SympyAlgebra
        Holds q and dq (shape (n, 1)) and lowers the kinematic constants.
    s : shape (n, 1)
        dqr - dq, the reference velocity's offset from the measured one (the law's
        s = e' + Lambda e): the reference velocity is dq + s.
    ddqr : shape (n, 1)
        Reference acceleration (the law's ddqr + Lambda e').
    theta : shape (13 n, 1)
        Standard parameters (:func:`ctgen.dynamics.regressor.standard_names` order),
        numbers or symbols.

    Returns
    -------
    torque : shape (n, 1)
        M ddqr + C(q, dq) (dq + s) + G + F(dq), C Christoffel's: equal to
        :func:`ctgen.dynamics.regressor.slotine_li_torque` at dqr = dq + s.
    rate : shape (13 n, 1)
        Yr^T s, in theta's order: ten per body, then fv, fc, Ia per joint; equal to the
        gradient of s^T torque in theta.
    """
    n = chain.nq
    q, dq = algebra.q, algebra.dq
    cross, dot, column = algebra.cross, algebra.dot, algebra.column
    bodies = joint_bodies(chain, algebra.constant, standard_bodies(theta, n, algebra))
    zero = algebra.zeros(3, 1)
    w, v = zero, zero  # the motion for joint rates p = dq + s / 2
    wu, vu = zero, zero  # u, the motion for joint rates s
    alpha, beta = zero, -algebra.constant(chain.gravity)
    frames, forces, body_rates = [], [], []
    for i, (body, joint) in enumerate(zip(bodies, chain.joints)):
        pose = body.fixed @ algebra.motion(joint, joint_angle(body, q[i]))
        offset = pose[:3, 3]
        E = pose[:3, :3].T  # coordinates of the previous joint frame -> this one
        w, v = _motion_to_child(E, offset, cross, w, v)
        wu, vu = _motion_to_child(E, offset, cross, wu, vu)
        alpha, beta = _motion_to_child(E, offset, cross, alpha, beta)
        rate_p, rate_u, rate_4 = body.axis * (dq[i] + 0.5 * s[i]), body.axis * s[i], body.axis * (0.25 * s[i])
        # the joint's velocity product v x S (dq_i + s_i / 2) - (u / 4) x S s_i (a motion:
        # angular, linear); the joint's own rate drops out of it (S x S = 0), so the
        # motions are crossed before it is added
        if body.revolute:
            alpha = alpha + body.axis * ddqr[i] + cross(w, rate_p) - cross(wu, rate_4)
            beta = beta + cross(v, rate_p) - cross(vu, rate_4)
            w, wu = w + rate_p, wu + rate_u
        else:
            beta = beta + body.axis * ddqr[i] + cross(w, rate_p) - cross(wu, rate_4)
            v, vu = v + rate_p, vu + rate_u
        inertial = body.inertial
        w4 = 0.25 * wu
        origin = beta + cross(w, v) - cross(w4, vu)  # a_o
        k = _MotionMatrices(w, wu, w4, alpha)
        moment = column(_euler(inertial.inertia, alpha, k)) + cross(inertial.first_moment, origin)
        force = inertial.mass * origin + column(k.k_times(inertial.first_moment))
        forces.append([moment, force])
        frames.append((E, offset))
        first = cross(origin, wu) + column(k.k_transpose_times(vu))
        body_rates += [dot(vu, origin), first[0], first[1], first[2], *_inertia_rates(wu, alpha, k)]
    tau = [None] * n
    for i in reversed(range(n)):
        body = bodies[i]
        moment, force = forces[i]
        tau[i] = (dot(body.axis, moment if body.revolute else force) + body.armature * ddqr[i]
                  + body.viscous * dq[i] + body.coulomb * algebra.sign(dq[i]))
        if i > 0:
            E, offset = frames[i]
            moment_parent, force_parent = force_to_parent(algebra, E.T, offset, moment, force)
            forces[i - 1][0] += moment_parent
            forces[i - 1][1] += force_parent
    joint_rates = []
    for i in range(n):
        joint_rates += [s[i] * dq[i], s[i] * algebra.sign(dq[i]), s[i] * ddqr[i]]
    return column(tau), column(body_rates + joint_rates)
