"""Dynamics, regroup: the part of each body its joint cannot turn, moved to the parent.

A revolute joint turns its body about the joint's axis a (unit, through the joint frame's
origin). Part of the body's inertia is unchanged by that turn: the mass m, the first
moment along the axis mu a (mu = a . h) and an inertia lam (I - a a^T) about the origin.
Turned about a, that part stays where it is, so it moves exactly as if it were fixed to
the parent: added to the parent (through the joint's fixed placement) it leaves the
kinetic and potential energy, hence every torque, unchanged. The first body's part goes
to the fixed base, where it does nothing. Done tip to base, each body taking what its
children gave it, this is the classical regrouping of the base inertial parameters
(Khalil and Kleinfinger 1987; Khalil and Dombre, *Modeling, Identification and Control
of Robots*, 2002, section 9.4: M_j, MZ_j and YY_j into body j-1, XXR_j = XX_j - YY_j),
written for any joint frame instead of DH frames.

What remains of a body has fewer non-zero parameters (m = 0, h perpendicular to a, one
diagonal inertia entry 0), and the recursive algorithms carry fewer terms: id in SX
instructions, UR5 545 -> 420, Panda 995 -> 862, puma560 582 -> 447, as many as the
numerical base parameters of :mod:`ctgen.dynamics.base_parameters` give (UR5 420, puma560
444), but exact: every number is a sum of products of the spec's, in sympy, the same on
every machine. The remainder is not a physical body (zero mass, a first moment), so only
the algorithms linear in the parameters use it: recursive Newton-Euler and the CRBA. The
ABA keeps the physical bodies, since its articulated inertias need them.

Prismatic joints are left alone (their bodies' rotational inertia could move too; no arm
we ship needs it).
"""

from __future__ import annotations

import sympy as sp

from ctgen.dynamics.algebra import SympyAlgebra
from ctgen.dynamics.chain import Chain
from ctgen.dynamics.crba import added, to_parent
from ctgen.dynamics.newton_euler import JointBody, Standard, joint_bodies


def invariant_part(inertial: Standard, axis: sp.Matrix) -> Standard:
    """The part of a body's standard parameters that a turn about ``axis`` leaves unchanged.

    Parameters
    ----------
    inertial : Standard
        m, h = m c (3, 1) and Io (3, 3) about the joint frame's origin, that frame's
        coordinates (sympy).
    axis : sympy.Matrix, shape (3, 1)
        The joint's unit axis through the origin.

    Returns
    -------
    Standard
        m, (a . h) a and lam (I - a a^T). For a coordinate axis lam is the last of the two
        diagonal entries across the axis (YY for z, Khalil's choice; ZZ for x and y), which
        is then 0 in what remains; for any other axis lam = 0.
    """
    across = [k for k in range(3) if axis[k] == 0]
    lam = inertial.inertia[across[1], across[1]] if len(across) == 2 else sp.Integer(0)
    along = (axis.T * inertial.first_moment)[0, 0]
    return Standard(inertial.mass, along * axis, lam * (sp.eye(3) - axis * axis.T))


def _less(a: Standard, b: Standard) -> Standard:
    return Standard(a.mass - b.mass, a.first_moment - b.first_moment, a.inertia - b.inertia)


def regrouped_parameters(chain: Chain, values: dict) -> list[tuple]:
    """Per joint, base to tip: (Standard, viscous, coulomb, armature) with every revolute
    joint's invariant part moved to its parent (module docstring).

    Parameters
    ----------
    chain : Chain
    values : dict
        Parameter symbols of the chain with their numbers; those left out stay symbols
        (``{}`` regroups in the spec's symbols, exactly, as the tests do).

    Returns
    -------
    list of (Standard, sympy.Expr, sympy.Expr, sympy.Expr)
        The ``standard`` argument of :func:`ctgen.dynamics.newton_euler.inverse_dynamics`
        and :func:`ctgen.dynamics.crba.inertia_matrix`, before lowering.
    """
    def number(value):
        return sp.sympify(value).subs(values)

    bodies: list[JointBody] = joint_bodies(chain, number)
    parts = [body.inertial for body in bodies]
    algebra = SympyAlgebra(chain.nq)
    for i in reversed(range(chain.nq)):
        body = bodies[i]
        if not body.revolute:
            continue
        moved = invariant_part(parts[i], body.axis)
        parts[i] = _less(parts[i], moved)
        if i > 0:
            # turned about its own axis the part is unchanged, so the placement at angle 0
            # (motion = I) places it for every q
            placement = (body.fixed[:3, :3], sp.eye(3), body.fixed[:3, 3])
            parts[i - 1] = added(parts[i - 1], to_parent(algebra, moved, placement))
    return [(Standard(sp.expand(p.mass), p.first_moment.applyfunc(sp.expand), p.inertia.applyfunc(sp.expand)),
             *(number(c) for c in coefficients))
            for p, coefficients in zip(parts, zip(chain.viscous, chain.coulomb, chain.armature))]


def regrouped_bodies(chain: Chain, values: dict, constant) -> list[tuple]:
    """:func:`regrouped_parameters` lowered by ``constant`` (an algebra's), ready to pass as
    ``standard``."""
    return [(Standard(*(constant(v) for v in (inertial.mass, inertial.first_moment, inertial.inertia))),
             *(constant(c) for c in coefficients))
            for inertial, *coefficients in regrouped_parameters(chain, values)]
