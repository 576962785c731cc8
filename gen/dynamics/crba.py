"""Dynamics, CRBA: the inertia matrix M(q) by the composite-rigid-body algorithm (SX or sympy).

Featherstone's CRBA with every quantity in the frame of the joint that moves it, on the
joint-frame bodies of :mod:`ctgen.dynamics.newton_euler`, so that each motion subspace
S_i is a constant unit axis:

    backward, tip to base:  Ic_i = I_i + sum over the child c of X_c^T Ic_c X_c
    per joint i:            F = Ic_i S_i,   M_ii = S_i^T F (+ armature)
                            up the ancestors j of i:  F = X^* F,  M_ji = M_ij = S_j^T F

A composite inertia is kept as its standard parameters (mass m, first moment h = m c and
inertia Io about the frame origin, :class:`~ctgen.dynamics.newton_euler.Standard`) and
moved to the parent's frame (rotation R, offset p of the child's origin) by the cheap
formulas h' = R h + m p and Io' = R Io R^T - [p]x [h']x - [R h]x [p]x, with only the six
distinct entries of the symmetric Io' formed. The bodies' own standard parameters are
folded from the spec's constants in sympy before lowering, so a leaf body costs nothing.
The graph grows as O(n^2) (one force propagated per pair), against the Lagrange sum's
O(n^3): the Panda's M is 598 SX instructions against Lagrange's 2850 (``ctgen generate``'s
header prints the counts).
"""

from __future__ import annotations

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
        return rotated(algebra, fixed, rotated(algebra, motion, inertia))
    return rotated(algebra, fixed @ motion, inertia)


def is_signed_permutation(matrix) -> bool:
    """Whether every entry of a 3x3 constant is exactly 0, 1 or -1 (False when symbolic)."""
    entries = [matrix[i, j] for i in range(3) for j in range(3)]
    if any(not (e.is_constant() if hasattr(e, "is_constant") else e.is_number) for e in entries):
        return False
    return all(float(e) in (0.0, 1.0, -1.0) for e in entries)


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
    shift = -(skew(algebra, offset) @ skew(algebra, h_parent)) - skew(algebra, h_rotated) @ skew(algebra, offset)
    io = symmetric(algebra, lambda i, j: turned[i, j] + shift[i, j])
    return Standard(m, h_parent, io)


def added(a: Standard, b: Standard) -> Standard:
    """The inertia of two bodies in one frame."""
    return Standard(a.mass + b.mass, a.first_moment + b.first_moment, a.inertia + b.inertia)


def _force(algebra, inertial: Standard, axis, revolute: bool) -> tuple:
    """F = I S as (moment, force): revolute S = (axis, 0), prismatic S = (0, axis)."""
    m, h, inertia = inertial.mass, inertial.first_moment, inertial.inertia
    if revolute:
        return inertia @ axis, algebra.cross(axis, h)
    return algebra.cross(h, axis), axis * m


def inertia_matrix(chain: Chain, algebra, standard: list | None = None):
    """M(q) of ``chain`` by the CRBA (module docstring), armature included.

    Parameters
    ----------
    chain : Chain
    algebra : ctgen.dynamics.algebra.CasadiAlgebra or SympyAlgebra
        Holds q (shape (n, 1)) and lowers the chain's constants and motions.
    standard : list of (Standard, viscous, coulomb, armature), optional
        Parameters to use instead of the chain's, in the algebra
        (:func:`ctgen.dynamics.newton_euler.joint_bodies`).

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
    entries = [[None] * n for _ in range(n)]
    for i in reversed(range(n)):
        body = bodies[i]
        moment, force = _force(algebra, composite[i], body.axis, body.revolute)
        entries[i][i] = algebra.dot(body.axis, moment if body.revolute else force) + body.armature
        for j in reversed(range(i)):
            fixed, motion, offset = frames[j + 1]
            moment, force = force_to_parent(algebra, fixed @ motion, offset, moment, force)
            parent = bodies[j]
            entries[j][i] = entries[i][j] = algebra.dot(parent.axis, moment if parent.revolute else force)
    return algebra.matrix(entries)
