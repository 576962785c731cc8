"""Dynamics, CRBA: the inertia matrix M(q) by the composite-rigid-body algorithm (SX or sympy).

Featherstone's CRBA with every quantity in the frame of the joint that moves it, on the
joint-frame bodies of :mod:`ctgen.dynamics.newton_euler`, so that each motion subspace
S_i is a constant unit axis:

    backward, tip to base:  Ic_i = I_i + sum over the child c of X_c^T Ic_c X_c
    per joint i:            F = Ic_i S_i,   M_ii = S_i^T F (+ armature)
                            up the ancestors j of i:  F = X^* F,  M_ji = M_ij = S_j^T F

A composite inertia is kept as its standard parameters (mass m, first moment h = m c and
inertia Io about the frame origin, :class:`~ctgen.dynamics.newton_euler.Standard`) and
moved to the parent's frame (rotation R, offset p of the child's origin) by
h' = R h + m p and Io' = R Io R^T + m (|p|^2 1 - p p^T) + 2 (p . R h) 1 - R h p^T - p (R h)^T,
written out entry by entry so that the constant part folds into one number
(:func:`to_parent`), and R Io R^T turning only the plane a joint's axis turns
(:func:`turned_in_plane`). An off-diagonal entry may also be taken lower down the tree, as
S_j carried down dotted with F_i (:func:`inertia_matrix`, :func:`meeting_depths`).
The bodies' own standard parameters are folded from the spec's constants in sympy before
lowering, so a leaf body costs nothing. The graph grows as O(n^2) (one force propagated
per pair), against the Lagrange sum's O(n^3): the Panda's M is 515 SX instructions against
Lagrange's 2850 (``ctgen generate``'s header prints the counts).
"""

from __future__ import annotations

import casadi as ca
import sympy as sp

from ctgen.dynamics.chain import Chain
from ctgen.dynamics.newton_euler import Standard, force_to_parent, joint_bodies, joint_placements


def skew(algebra, v):
    """[v]x, the matrix of v x . in the algebra."""
    return algebra.matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def symmetric(algebra, entry):
    """The symmetric 3x3 matrix whose (i, j) entry, i <= j, is entry(i, j): the lower
    entries are never formed, so the graph holds six of the nine."""
    upper = {(i, j): entry(i, j) for i in range(3) for j in range(i, 3)}
    return algebra.matrix([[upper[min(i, j), max(i, j)] for j in range(3)] for i in range(3)])


def rotated(algebra, rotation, inertia):
    """R Io R^T, symmetric, six entries formed."""
    left = rotation @ inertia
    return symmetric(algebra, lambda i, j: algebra.dot(left[i, :].T, rotation[j, :].T))


def turned_inertia(algebra, fixed, motion, inertia):
    """R I R^T for R = fixed @ motion and a symmetric I: one factor at a time when the
    fixed rotation is a signed permutation (it then only moves and negates entries), else
    with the product, whose entries mix cos and sin once for all nine products."""
    if is_signed_permutation(fixed):
        return rotated(algebra, fixed, turned_in_plane(algebra, motion, inertia))
    return rotated(algebra, fixed @ motion, inertia)


def turned_in_plane(algebra, motion, inertia):
    """Q I Q^T for a rotation Q about a coordinate axis k, which turns only the plane (i, j)
    of the other two: I_kk is unchanged, (I_ik, I_jk) turns as a vector, and of the plane's
    2x2 block the second diagonal entry is the trace, which the turn keeps, less the first
    (20 operations where the full product takes 27). Any other rotation: :func:`rotated`."""
    plane = rotation_plane(motion)
    if plane is None:
        return rotated(algebra, motion, inertia)
    k, i, j = plane
    q = motion
    first_row_ii = q[i, i] * inertia[i, i] + q[i, j] * inertia[i, j]  # (Q I)_ii
    first_row_ij = q[i, i] * inertia[i, j] + q[i, j] * inertia[j, j]  # (Q I)_ij
    turned_ii = first_row_ii * q[i, i] + first_row_ij * q[i, j]
    upper = {
        (i, i): turned_ii,
        (i, j): first_row_ii * q[j, i] + first_row_ij * q[j, j],
        (j, j): (inertia[i, i] + inertia[j, j]) - turned_ii,
        (i, k): q[i, i] * inertia[i, k] + q[i, j] * inertia[j, k],
        (j, k): q[j, i] * inertia[i, k] + q[j, j] * inertia[j, k],
        (k, k): inertia[k, k],
    }
    return symmetric(algebra, lambda a, b: upper[(a, b)] if (a, b) in upper else upper[(b, a)])


def rotation_plane(motion) -> tuple[int, int, int] | None:
    """(k, i, j) when ``motion`` is a rotation about coordinate axis k (row and column k
    those of the identity, as constants), i < j the other two; else None."""
    for k in range(3):
        others = [a for a in range(3) if a != k]
        if _constant_value(motion[k, k]) == 1.0 and all(
                _constant_value(motion[k, a]) == 0.0 and _constant_value(motion[a, k]) == 0.0 for a in others):
            return (k, *others)
    return None


def _constant_value(entry) -> float | None:
    """An SX or sympy entry's value when it is a constant, else None."""
    # (sympy's is_constant() is another question: whether an expression varies with its symbols)
    constant = entry.is_constant() if isinstance(entry, ca.SX) else sp.sympify(entry).is_number
    return float(entry) if constant else None


def is_signed_permutation(matrix) -> bool:
    """Whether every entry of a 3x3 constant is exactly 0, 1 or -1 (False when symbolic)."""
    values = [_constant_value(matrix[i, j]) for i in range(3) for j in range(3)]
    return all(v in (0.0, 1.0, -1.0) for v in values)


def to_parent(algebra, inertial: Standard, placement: tuple) -> Standard:
    """A composite inertia given in a child's joint frame, in its parent's frame.

    Parameters
    ----------
    inertial : Standard
        m, h (3, 1) and Io (3, 3) in the child's frame.
    placement : (fixed, motion, offset)
        The child's axes in parent coordinates are fixed @ motion (3, 3); offset (3, 1)
        is the child's origin in the parent's frame (m); the inertia is turned as
        :func:`turned_inertia` says.
    """
    fixed, motion, offset = placement
    m, h, inertia = inertial.mass, inertial.first_moment, inertial.inertia
    h_rotated = (fixed @ motion) @ h
    h_parent = h_rotated + offset * m
    turned = turned_inertia(algebra, fixed, motion, inertia)
    io = symmetric(algebra, lambda i, j: turned[i, j] + _shift(m, offset, h_rotated, i, j))
    return Standard(m, h_parent, io)


def _shift(m, p, r, i, j):
    """Entry (i, j) of what moving the origin by p adds to an inertia with first moment r
    about the old origin: -[p]x [r + m p]x - [r]x [p]x = m (|p|^2 1 - p p^T)
    + 2 (p . r) 1 - r p^T - p r^T. Written out so that the constant part folds into one
    number and each product of p and r is formed once (the product of the skew matrices
    forms p_i r_j twice, with opposite signs in the diagonal)."""
    if i == j:
        others = [k for k in range(3) if k != i]
        constant = m * sum(p[k] * p[k] for k in others)
        return sum((2 * p[k] * r[k] for k in others), constant)
    return -(m * p[i] * p[j]) - (r[i] * p[j] + p[i] * r[j])


def added(a: Standard, b: Standard) -> Standard:
    """The inertia of two bodies in one frame."""
    return Standard(a.mass + b.mass, a.first_moment + b.first_moment, a.inertia + b.inertia)


def _force(algebra, inertial: Standard, axis, revolute: bool) -> tuple:
    """F = I S as (moment, force): revolute S = (axis, 0), prismatic S = (0, axis)."""
    m, h, inertia = inertial.mass, inertial.first_moment, inertial.inertia
    if revolute:
        return inertia @ axis, algebra.cross(axis, h)
    return algebra.cross(h, axis), axis * m


def inertia_matrix(chain: Chain, algebra, standard: list | None = None, depths: list | None = None):
    """M(q) of ``chain`` by the CRBA (module docstring), armature included.

    Each off-diagonal entry M_ji = M_ij (j an ancestor of i) is a power, the same in
    every frame between the two joints: the motion S_j carried down to frame m dotted
    with the force F_i = Ic_i S_i carried up to it. The classical CRBA carries the force
    all the way up (m = j, where the dot product is one component); carrying S_j part of
    the way down can be cheaper, since one S_j carried down serves every i below it while
    each F_i is carried alone. In SX the frames are chosen by instruction count
    (:func:`meeting_depths`); in sympy the classical one is kept.

    Parameters
    ----------
    chain : Chain
    algebra : ctgen.dynamics.algebra.CasadiAlgebra or SympyAlgebra
        Holds q (shape (n, 1)) and lowers the chain's constants and motions.
    standard : list of (Standard, viscous, coulomb, armature), optional
        Parameters to use instead of the chain's, in the algebra
        (:func:`ctgen.dynamics.newton_euler.joint_bodies`).
    depths : list of int, optional
        How far down each joint's motion is carried (:func:`meeting_depths`; j <= depths[j]
        < n); by default searched in SX, classical (depths[j] = j) in sympy.

    Returns
    -------
    shape (n, n), in the algebra, symmetric
    """
    n = chain.nq
    bodies = joint_bodies(chain, algebra.constant, standard)
    frames = joint_placements(algebra, chain, bodies)
    composite = [body.inertial for body in bodies]
    for i in reversed(range(1, n)):
        composite[i - 1] = added(composite[i - 1], to_parent(algebra, composite[i], frames[i]))
    powers = _Powers(algebra, bodies, frames, composite)
    diagonal = [powers.diagonal(i) for i in range(n)]

    def matrix(depths: list):
        entries = [[diagonal[i] if i == j else None for j in range(n)] for i in range(n)]
        for i in range(n):
            for j in range(i):
                entries[j][i] = entries[i][j] = powers.power(j, i, min(i, depths[j]))
        return algebra.matrix(entries)

    if depths is not None:
        return matrix(depths)
    classical = list(range(n))
    if algebra.instructions is None:
        return matrix(classical)
    return matrix(meeting_depths(classical, lambda trial: algebra.instructions(matrix(trial))))


def meeting_depths(start: list, size) -> list:
    """How far down each joint's motion S_j is carried, by descent on ``size``.

    Pair (j, i) meets in frame min(i, depths[j]); depths[j] = j is the classical CRBA.
    Starting from ``start``, each joint's depth in turn (base first) is replaced by the
    one that makes ``size`` smallest, the others held, until a pass changes nothing. One
    depth per joint and not one frame per pair, because what makes carrying S_j down pay
    is that every pair of its row shares it (pair by pair, the UR5's search stops at 244
    instead of 238). A greedy search, so a local minimum, never larger than ``start``'s;
    deterministic (joints and depths in order, ties kept). The UR5's M: 252 -> 238 SX
    instructions, the base joint's S_0 carried to frame 2 (0-based); the Panda's stays classical.
    """
    depths, best = list(start), size(start)
    changed = True
    while changed:
        changed = False
        for j in range(len(depths) - 1):
            for depth in range(j, len(depths)):
                trial = depths[:j] + [depth] + depths[j + 1:]
                trial_size = size(trial) if depth != depths[j] else best
                if trial_size < best:
                    depths, best, changed = trial, trial_size, True
    return depths


class _Powers:
    """The forces F_i carried up and the motions S_j carried down, each formed once, when
    first asked for (frame m of pair (j, i): F_i in m, S_j in m)."""

    def __init__(self, algebra, bodies, frames, composite):
        self.algebra, self.bodies, self.frames = algebra, bodies, frames
        self.forces, self.motions = {}, {}
        zero = algebra.zeros(3, 1)
        for i, body in enumerate(bodies):
            self.forces[i, i] = _force(algebra, composite[i], body.axis, body.revolute)
            self.motions[i, i] = (body.axis, zero) if body.revolute else (zero, body.axis)

    def diagonal(self, i: int):
        """M_ii = S_i^T Ic_i S_i, plus the armature."""
        return self._along_axis(i, *self.forces[i, i]) + self.bodies[i].armature

    def _along_axis(self, j: int, moment, force):
        """S_j^T F for a force F in frame j: one component."""
        body = self.bodies[j]
        return self.algebra.dot(body.axis, moment if body.revolute else force)

    def force(self, i: int, m: int) -> tuple:
        """F_i as (moment, force) in frame m <= i."""
        if (i, m) not in self.forces:
            fixed, motion, offset = self.frames[m + 1]
            self.forces[i, m] = force_to_parent(self.algebra, fixed @ motion, offset, *self.force(i, m + 1))
        return self.forces[i, m]

    def motion(self, j: int, m: int) -> tuple:
        """S_j as (angular, linear velocity of the origin) in frame m >= j."""
        if (j, m) not in self.motions:
            self.motions[j, m] = motion_to_child(self.algebra, self.frames[m], *self.motion(j, m - 1))
        return self.motions[j, m]

    def power(self, j: int, i: int, m: int):
        """M_ji, met in frame m: one component of F_i when m = j, else S_j . F_i."""
        moment, force = self.force(i, m)
        if m == j:
            return self._along_axis(j, moment, force)
        angular, linear = self.motion(j, m)
        return self.algebra.dot(angular, moment) + self.algebra.dot(linear, force)


def motion_to_child(algebra, placement: tuple, angular, linear) -> tuple:
    """A spatial motion of a parent's frame (angular velocity, velocity of its origin;
    parent coordinates) in the child's frame: (R^T w, R^T (v + w x p)), the dual of
    :func:`ctgen.dynamics.newton_euler.force_to_parent`, so that power is the same in both."""
    fixed, motion, offset = placement
    to_child = (fixed @ motion).T
    return to_child @ angular, to_child @ (linear + algebra.cross(angular, offset))
