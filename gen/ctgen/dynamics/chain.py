"""Dynamics, chain: a validated spec as a kinematic chain of homogeneous transforms.

Every placement convention reduces to one form per joint i:

    T_{i-1,i}(q_i) = A_i * Motion(axis_i, q_i) * B_i

where A_i and B_i are constant transforms and Motion is a rotation about (revolute) or a
translation along (prismatic) the unit axis. Standard DH: A = I, axis z,
B = Rz(theta) Tz(d) Tx(a) Rx(alpha). Modified DH: A = Rx(alpha) Tx(a), axis z,
B = Rz(theta) Tz(d). URDF-style origin: A = Trans(xyz) Rot(rpy), B = I; a URDF chain
with fixed joints merged gives A directly as one matrix. The link that
joint i moves is attached to the frame after B_i.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ctgen.common.geometry import (
    homogeneous,
    rotation_about,
    rotation_rpy,
    rotation_x,
    rotation_z,
    translation,
    unit,
)
from ctgen.spec.types import JointSpec, RobotSpec


@dataclass(frozen=True)
class Joint:
    """One joint in the normalised form ``A * Motion(axis, q) * B``.

    Attributes
    ----------
    name : str
    kind : {"revolute", "prismatic"}
    before : sympy.Matrix, shape (4, 4)
        A: previous link frame to the joint frame.
    axis : sympy.Matrix, shape (3, 1)
        Unit joint axis in the joint frame.
    after : sympy.Matrix, shape (4, 4)
        B: moved joint frame to the link frame.
    """

    name: str
    kind: str
    before: sp.Matrix
    axis: sp.Matrix
    after: sp.Matrix


@dataclass(frozen=True)
class Link:
    """Inertial data of a link in its own frame (kg, m, kg m^2)."""

    mass: sp.Expr
    com: sp.Matrix
    inertia: sp.Matrix


@dataclass(frozen=True)
class Chain:
    """A serial chain: joint i moves link i; gravity in the base frame (m/s^2).

    Attributes
    ----------
    joints : tuple of Joint
    links : tuple of Link
    gravity : sympy.Matrix, shape (3, 1)
    viscous, coulomb, armature : tuple of sympy.Expr
        Per-joint friction coefficients and reflected rotor inertia.
    frames : tuple of ctgen.spec.types.FrameSpec
        The frames kinematics can be generated for, each on a link (or the base).
    tip : str or None
        The name of the tip frame.
    """

    joints: tuple
    links: tuple
    gravity: sp.Matrix
    viscous: tuple
    coulomb: tuple
    armature: tuple
    frames: tuple = ()
    tip: str | None = None

    @property
    def nq(self) -> int:
        return len(self.joints)


@dataclass(frozen=True)
class JointFrame:
    """Where joint i and its link are, in the base frame, in some algebra's matrices.

    Attributes
    ----------
    axis : (3, 1)
        The joint's unit axis in base coordinates.
    origin : (3, 1)
        The origin of the joint frame (a point of the axis), base frame (m).
    link : (4, 4)
        The pose of the link frame (after B_i) in the base frame.
    """

    axis: object
    origin: object
    link: object


def joint_frames(chain: Chain, algebra) -> list[JointFrame]:
    """Forward kinematics of every joint and link of ``chain``, base to tip, in ``algebra``
    (:mod:`ctgen.dynamics.algebra`: sympy or SX); the one place that multiplies the
    chain's transforms, shared by the dynamics and the generated kinematics."""
    q, c = algebra.q, algebra.constant
    frame = algebra.eye(4)
    out = []
    for i, joint in enumerate(chain.joints):
        joint_frame = frame @ c(joint.before)
        axis = joint_frame[:3, :3] @ c(joint.axis)
        frame = joint_frame @ algebra.motion(joint, q[i]) @ c(joint.after)
        out.append(JointFrame(axis, joint_frame[:3, 3], frame))
    return out


def joint_motion(joint: Joint, q) -> sp.Matrix:
    """Motion(axis, q) of a joint as a 4x4 transform."""
    if joint.kind == "revolute":
        return homogeneous(rotation_about(joint.axis, q))
    return translation(*(joint.axis * q))


def _normalise(joint: JointSpec) -> Joint:
    if joint.placement == "matrix":
        return Joint(joint.name, joint.type, joint.origin_matrix, unit(joint.axis), sp.eye(4))
    if joint.placement == "origin":
        before = translation(*joint.origin_xyz) * homogeneous(rotation_rpy(*joint.origin_rpy))
        return Joint(joint.name, joint.type, before, unit(joint.axis), sp.eye(4))
    a, alpha, d, theta = (joint.dh[k] for k in ("a", "alpha", "d", "theta"))
    z_axis = sp.Matrix([0, 0, 1])
    if joint.placement == "dh":
        after = (homogeneous(rotation_z(theta)) * translation(0, 0, d)
                 * translation(a, 0, 0) * homogeneous(rotation_x(alpha)))
        return Joint(joint.name, joint.type, sp.eye(4), z_axis, after)
    before = homogeneous(rotation_x(alpha)) * translation(a, 0, 0)
    after = homogeneous(rotation_z(theta)) * translation(0, 0, d)
    return Joint(joint.name, joint.type, before, z_axis, after)


def chain_from_spec(spec: RobotSpec) -> Chain:
    """Normalise every joint of ``spec``; parameters stay symbolic."""
    return Chain(
        joints=tuple(_normalise(j) for j in spec.joints),
        links=tuple(Link(j.mass, sp.Matrix(j.com), j.inertia) for j in spec.joints),
        gravity=sp.Matrix(spec.gravity),
        viscous=tuple(j.viscous for j in spec.joints),
        coulomb=tuple(j.coulomb for j in spec.joints),
        armature=tuple(j.armature for j in spec.joints),
        frames=spec.frames,
        tip=spec.tip_frame,
    )
