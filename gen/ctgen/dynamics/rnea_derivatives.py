"""Dynamics, RNEA derivatives: dtau/dq and dtau/d(dq) of inverse dynamics, analytically (SX).

Carpentier and Mansard, "Analytical Derivatives of Rigid Body Dynamics Algorithms" (RSS
2018), the recursions of Pinocchio's ``computeRNEADerivatives``. Pinocchio writes every
quantity in the world frame, where joint j's motion subspace is S_j = (a_j, p_j x a_j)
and a turn of joint j moves what it carries by S_j x (d S_i/dq_j = S_j x S_i, j before i):

    forward, base to tip:  v_i = v_(i-1) + S_i dq_i,   dVdq_i = v_(i-1) x S_i (= v_i x S_i)
                           a_i = a_(i-1) + S_i ddq_i + dVdq_i dq_i          (a_0 = -g)
                           dAdq_i = a_(i-1) x S_i + v_(i-1) x dVdq_i,   dAdv_i = 2 dVdq_i
                           h_i = I_i v_i,   f_i = I_i a_i + v_i x* h_i
                           B_i = v_i x* I_i - I_i v_i x + (. x* h_i)
    backward, tip to base: Y_i, B_i, f_i the sums over the subtree (k >= i)
    i <= j:  dtau_i/dq_j    = S_i . (Y_j dAdq_j + B_j dVdq_j + S_j x* f_j)
             dtau_i/d(dq_j) = S_i . (Y_j dAdv_j + B_j S_j)
    i > j:   dtau_i/dq_j    = (Y_i S_i) . dAdq_j + (B_i^T S_i) . dVdq_j
             dtau_i/d(dq_j) = (Y_i S_i) . dAdv_j + (B_i^T S_i) . S_j

Every term is covariant (a motion, a force, an inertia-like map from motions to forces),
and each entry is a power, the same in every frame. So here, as in the CRBA
(:mod:`ctgen.dynamics.crba`), each quantity of joint j is formed in joint j's own frame,
where S_j is a constant unit axis, the bodies' parameters are numbers (the regrouped ones,
mostly zeros) and the composites are moved up one cheap joint transform at a time; the
column forces of the upper triangle and Y_i S_i, B_i^T S_i of the lower are carried up
the chain to the frame where the other factor is (Y_i S_i carried up is the CRBA's own
force, shared with M's graph), or S_i carried down to meet them (``depths``). On the
world frame's dense rotations the same recursions are half as large again (Panda: 5409
SX instructions with M, against 3568).

B is sparse in any frame: with I = [[J, [c]x], [-[c]x, m]] (c the first moment) and
v = (w, u), the blocks of v x* I - I v x acting on a motion's linear part cancel those of
. x* h, leaving

    B (x_w, x_u) = (K x_w, 2 x_w x L),
    K = [w]x J - J [w]x - [u]x [c]x - [c]x [u]x - [h_ang]x,   L = h_lin,

so a composite B is a 3x3 K (its symmetric part and the vector of its skew part) and the
subtree's linear momentum L, moved to the parent as K' = R K R^T - 2 [p]x [R L]x, L' = R L.
The joint friction adds diag(viscous) to dtau/d(dq) (Coulomb's sign has derivative 0 away
from dq = 0, as CasADi's AD takes it); the armature only adds to M.
"""

from __future__ import annotations

import casadi as ca

from ctgen.dynamics.chain import Chain
from ctgen.dynamics.crba import added, motion_to_child, symmetric, to_parent, turned_inertia
from ctgen.dynamics.newton_euler import Standard, force_to_parent, joint_bodies, joint_placement


def _motion_cross(algebra, v, m):
    """v x m for spatial motions (angular, linear): (w x a, w x b + u x a)."""
    (w, u), (a, b) = v, m
    cross = algebra.cross
    return cross(w, a), cross(w, b) + cross(u, a)


def _force_cross(algebra, v, f):
    """v x* f, a spatial motion acting on a spatial force: (w x n + u x f, w x f)."""
    (w, u), (n, force) = v, f
    cross = algebra.cross
    return cross(w, n) + cross(u, force), cross(w, force)


def _inertia_times(algebra, inertial: Standard, m):
    """I m for a spatial inertia given by its standard parameters (about the world origin)."""
    a, b = m
    cross = algebra.cross
    c = inertial.first_moment
    return inertial.inertia @ a + cross(c, b), inertial.mass * b - cross(c, a)


def _dot(algebra, x, y):
    return algebra.dot(x[0], y[0]) + algebra.dot(x[1], y[1])


def _add(x, y):
    return x[0] + y[0], x[1] + y[1]


def _scaled(x, s):
    return x[0] * s, x[1] * s


def _skew(algebra, v):
    return algebra.matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _coupling_to_parent(algebra, coupling: tuple, placement: tuple) -> tuple:
    """A composite (K, L) of a child's frame in its parent's: with R the child's axes and
    p its origin, K' = R K R^T - 2 [p]x [R L]x, L' = R L, K kept as its symmetric part and
    the vector of its skew part: sym' = R sym R^T - (L' p^T + p L'^T) + 2 (p . L') 1,
    k' = R k - p x L'."""
    (sym, k), L = coupling
    fixed, motion, offset = placement
    rotation = fixed @ motion
    L_parent = rotation @ L
    turned = turned_inertia(algebra, fixed, motion, sym)
    trace = 2 * algebra.dot(offset, L_parent)
    sym_parent = symmetric(algebra, lambda i, j: turned[i, j] - (L_parent[i] * offset[j] + offset[i] * L_parent[j])
                           + (trace if i == j else 0))
    return (sym_parent, rotation @ k - algebra.cross(offset, L_parent)), L_parent


def _body_coupling(algebra, inertial: Standard, v, momentum) -> tuple:
    """(K, L) of the module docstring for one body, K as (symmetric part, skew vector)."""
    w, u = v
    J, c = inertial.inertia, inertial.first_moment
    wj = _skew(algebra, w) @ J
    trace = 2 * algebra.dot(u, c)
    sym = symmetric(algebra, lambda i, j: wj[i, j] + wj[j, i] - (c[i] * u[j] + u[i] * c[j]) + (trace if i == j else 0))
    return (sym, -momentum[0]), momentum[1]


def _coupling_times(algebra, coupling: tuple, x):
    """B x = (K x_w, 2 x_w x L)."""
    (sym, k), L = coupling
    return sym @ x[0] + algebra.cross(k, x[0]), 2 * algebra.cross(x[0], L)


def _coupling_transpose(algebra, coupling: tuple, s):
    """The moment of B^T s = (K^T s_w + 2 L x s_u, 0)."""
    (sym, k), L = coupling
    return sym @ s[0] - algebra.cross(k, s[0]) + 2 * algebra.cross(L, s[1])


def _composite_force(algebra, inertial: Standard, body) -> tuple:
    """Y_i S_i in frame i, built as :mod:`ctgen.dynamics.crba` builds it (so that its
    carries up the chain are the CRBA's, shared with M's graph)."""
    c = inertial.first_moment
    if body.revolute:
        return inertial.inertia @ body.axis, algebra.cross(body.axis, c)
    return algebra.cross(c, body.axis), body.axis * inertial.mass


def _component(body, f):
    """S . f for a force f in the joint's own frame: one component."""
    return f[0] if body.revolute else f[1]


def rnea_derivatives(chain: Chain, algebra, q, dq, ddq, standard: list | None = None,
                     gravity: bool = True, friction: bool = True, depths: list | None = None) -> tuple:
    """dtau/dq and dtau/d(dq) of tau = RNEA(q, dq, ddq) by :func:`partial_derivatives`,
    shape (n, n) each; without ``depths``, the smaller (in SX instructions) of the classical
    meeting (depths[i] = i) and S_i carried all the way down (depths[i] = n - 1): Panda
    3568 against 3618 with M, UR5 1766 against 1656 (a full search as the CRBA's,
    :func:`ctgen.dynamics.crba.meeting_depths`, gains 22 and 7 more for seconds of
    counting). Written for CasADi SX; an algebra without an instruction count keeps the
    classical meeting."""
    if depths is not None or algebra.instructions is None:
        return partial_derivatives(chain, algebra, q, dq, ddq, standard, gravity, friction, depths)
    n = chain.nq
    candidates = [partial_derivatives(chain, algebra, q, dq, ddq, standard, gravity, friction, trial)
                  for trial in (list(range(n)), [n - 1] * n)]
    return min(candidates, key=lambda parts: algebra.instructions(ca.vertcat(ca.vec(parts[0]), ca.vec(parts[1]))))


def partial_derivatives(chain: Chain, algebra, q, dq, ddq, standard: list | None = None,
                        gravity: bool = True, friction: bool = True, depths: list | None = None) -> tuple:
    """dtau/dq and dtau/d(dq) of tau = RNEA(q, dq, ddq) (module docstring), shape (n, n)
    each, the upper triangle's pairs meeting where ``depths`` says.

    Parameters
    ----------
    chain : Chain
        A serial chain (joint i's parent is joint i - 1).
    algebra : ctgen.dynamics.algebra.CasadiAlgebra
        Lowers the chain's constants and motions.
    q, dq, ddq : casadi.SX, shape (n, 1)
    standard : list of (Standard, viscous, coulomb, armature), optional
        The parameters :func:`ctgen.dynamics.newton_euler.inverse_dynamics` was given
        (the regrouped ones, :mod:`ctgen.dynamics.regroup`); the chain's by default.
    gravity, friction : bool
        Include gravity, and the viscous friction's diag(viscous) in dtau/d(dq).
    depths : list of int, optional
        Where the upper triangle's pairs meet: S_i is carried down to frame depths[i]
        (i <= depths[i] < n), the column forces up to it; by default depths[i] = i (every
        force carried up to the row's frame, where S_i . f is one component).

    Returns
    -------
    dtau_dq, dtau_ddq : casadi.SX, shape (n, n)
    """
    n = chain.nq
    bodies = joint_bodies(chain, algebra.constant, standard)
    frames = [joint_placement(algebra, body, joint, q[i]) for i, (body, joint) in enumerate(zip(bodies, chain.joints))]
    zero = algebra.zeros(3, 1)
    velocity = (zero, zero)
    acceleration = (zero, -algebra.constant(chain.gravity) if gravity else zero)
    S, dVdq, dAdq, forces, couplings = [], [], [], [], []
    for i, body in enumerate(bodies):
        s = (body.axis, zero) if body.revolute else (zero, body.axis)
        parent_velocity = motion_to_child(algebra, frames[i], *velocity) if i > 0 else (zero, zero)
        parent_acceleration = motion_to_child(algebra, frames[i], *acceleration)
        dv = _motion_cross(algebra, parent_velocity, s)
        da = _add(_motion_cross(algebra, parent_acceleration, s), _motion_cross(algebra, parent_velocity, dv))
        velocity = _add(parent_velocity, _scaled(s, dq[i]))
        acceleration = _add(_add(parent_acceleration, _scaled(s, ddq[i])), _scaled(dv, dq[i]))
        momentum = _inertia_times(algebra, body.inertial, velocity)
        forces.append(_add(_inertia_times(algebra, body.inertial, acceleration),
                           _force_cross(algebra, velocity, momentum)))
        couplings.append(_body_coupling(algebra, body.inertial, velocity, momentum))
        S.append(s)
        dVdq.append(dv)
        dAdq.append(da)
    composite = [body.inertial for body in bodies]
    for i in reversed(range(1, n)):
        fixed, motion, offset = frames[i]
        composite[i - 1] = added(composite[i - 1], to_parent(algebra, composite[i], frames[i]))
        forces[i - 1] = _add(forces[i - 1], force_to_parent(algebra, fixed @ motion, offset, *forces[i]))
        (sym, k), L = _coupling_to_parent(algebra, couplings[i], frames[i])
        (sym_p, k_p), L_p = couplings[i - 1]
        couplings[i - 1] = (sym_p + sym, k_p + k), L_p + L

    carried, motions = {}, {}

    def up(key, vector, j, m):
        """A force given in frame j, in frame m <= j (memoised per key)."""
        if m == j:
            return vector
        if (key, m) not in carried:
            fixed, motion, offset = frames[m + 1]
            carried[key, m] = force_to_parent(algebra, fixed @ motion, offset, *up(key, vector, j, m + 1))
        return carried[key, m]

    def down(i, m):
        """S_i in frame m >= i."""
        if m == i:
            return S[i]
        if (i, m) not in motions:
            motions[i, m] = motion_to_child(algebra, frames[m], *down(i, m - 1))
        return motions[i, m]

    if depths is None:
        depths = list(range(n))
    d_q = [[None] * n for _ in range(n)]
    d_v = [[None] * n for _ in range(n)]
    for j in range(n):
        fq = _add(_add(_inertia_times(algebra, composite[j], dAdq[j]), _coupling_times(algebra, couplings[j], dVdq[j])),
                  _force_cross(algebra, S[j], forces[j]))
        fv = _add(_inertia_times(algebra, composite[j], _scaled(dVdq[j], 2)), _coupling_times(algebra, couplings[j], S[j]))
        for i in range(j + 1):
            m = max(i, min(j, depths[i]))
            if m == i:
                d_q[i][j] = algebra.dot(bodies[i].axis, _component(bodies[i], up(("q", j), fq, j, i)))
                d_v[i][j] = algebra.dot(bodies[i].axis, _component(bodies[i], up(("v", j), fv, j, i)))
            else:
                d_q[i][j] = _dot(algebra, down(i, m), up(("q", j), fq, j, m))
                d_v[i][j] = _dot(algebra, down(i, m), up(("v", j), fv, j, m))
    for i in range(1, n):
        ys = _composite_force(algebra, composite[i], bodies[i])
        bts = _coupling_transpose(algebra, couplings[i], S[i])
        for j in reversed(range(i)):
            fixed, motion, offset = frames[j + 1]
            ys = force_to_parent(algebra, fixed @ motion, offset, *ys)
            bts = fixed @ (motion @ bts)
            d_q[i][j] = _dot(algebra, ys, dAdq[j]) + algebra.dot(bts, dVdq[j][0])
            d_v[i][j] = 2 * _dot(algebra, ys, dVdq[j]) + algebra.dot(bts, S[j][0])
    if friction:
        for i, body in enumerate(bodies):
            d_v[i][i] = d_v[i][i] + body.viscous
    return algebra.matrix(d_q), algebra.matrix(d_v)
