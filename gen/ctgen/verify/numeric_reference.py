"""Verify, numeric reference: numeric recursive Newton-Euler inverse dynamics in numpy.

A second formulation, independent of the Lagrange derivation: it shares only the
placement of the joints (``ctgen.dynamics.chain``), evaluated once to numbers, and computes
tau = M(q) qdd + N(q, dq) by propagating velocities and accelerations out from the base
and forces back in (Luh, Walker and Paul 1980), everything in base-frame coordinates.
Gravity enters as an upward acceleration of the base. ``ctgen validate`` checks every
generated function against it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from ctgen.dynamics.chain import Chain, chain_from_spec
from ctgen.spec.types import RobotSpec


@dataclass(frozen=True)
class NumericJoint:
    revolute: bool
    before: np.ndarray  # (4, 4)
    axis: np.ndarray  # (3,), unit, joint frame
    after: np.ndarray  # (4, 4)
    mass: float
    com: np.ndarray  # (3,), link frame
    inertia: np.ndarray  # (3, 3), about com, link frame
    viscous: float
    coulomb: float
    armature: float


def _numbers(matrix: sp.Matrix, values: dict) -> np.ndarray:
    return np.array(matrix.subs(values).evalf(), dtype=float)


def _number(expr, values: dict) -> float:
    return float(sp.sympify(expr).subs(values))


def numeric_chain(spec: RobotSpec, values: dict | None = None) -> list[NumericJoint]:
    """The chain of ``spec`` with its parameters replaced by numbers (nominal by default)."""
    values = spec.parameter_values if values is None else values
    chain: Chain = chain_from_spec(spec)
    out = []
    for i, (joint, link) in enumerate(zip(chain.joints, chain.links)):
        out.append(NumericJoint(
            revolute=joint.kind == "revolute",
            before=_numbers(joint.before, values),
            axis=_numbers(joint.axis, values).reshape(3),
            after=_numbers(joint.after, values),
            mass=_number(link.mass, values),
            com=_numbers(link.com, values).reshape(3),
            inertia=_numbers(link.inertia, values),
            viscous=_number(chain.viscous[i], values),
            coulomb=_number(chain.coulomb[i], values),
            armature=_number(chain.armature[i], values),
        ))
    return out


def _motion(joint: NumericJoint, q: float) -> np.ndarray:
    """4x4 transform of the joint's motion: rotation about, or translation along, its axis."""
    out = np.eye(4)
    k = joint.axis
    if joint.revolute:
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        out[:3, :3] = np.eye(3) + np.sin(q) * K + (1 - np.cos(q)) * K @ K
    else:
        out[:3, 3] = k * q
    return out


class NewtonEuler:
    """Inverse dynamics of one arm by the recursive Newton-Euler algorithm.

    Parameters
    ----------
    spec : RobotSpec
    values : dict, optional
        Parameter values (sympy symbol to float); the nominal ones by default.
    """

    def __init__(self, spec: RobotSpec, values: dict | None = None):
        self.joints = numeric_chain(spec, values)
        values = spec.parameter_values if values is None else values
        self.gravity = np.array([_number(g, values) for g in spec.gravity])

    @property
    def nq(self) -> int:
        return len(self.joints)

    def frame_pose(self, q, body: int, offset: np.ndarray) -> np.ndarray:
        """4x4 pose in the base frame of a frame on link ``body`` (-1: the base) with the
        numeric ``offset`` from that link's frame: the product of the chain's transforms."""
        frame = np.eye(4)
        for i, joint in enumerate(self.joints[:body + 1]):
            frame = frame @ joint.before @ _motion(joint, float(q[i])) @ joint.after
        return frame @ offset

    def inverse_dynamics(self, q, dq, qdd, gravity: bool = True, friction: bool = True) -> np.ndarray:
        """tau = M(q) qdd + V(q, dq) + F(dq) + G(q), shape (n,) (N m or N)."""
        q, dq, qdd = (np.asarray(v, dtype=float) for v in (q, dq, qdd))
        n = self.nq
        frame = np.eye(4)
        omega = np.zeros(3)
        alpha = np.zeros(3)
        # acceleration of the current reference point (the previous link frame's origin);
        # the base accelerates upwards at g, which adds the weight of every link
        accel = -self.gravity if gravity else np.zeros(3)
        point = np.zeros(3)
        axes, origins, forces, moments, coms = [], [], [], [], []
        for i, joint in enumerate(self.joints):
            joint_frame = frame @ joint.before
            z = joint_frame[:3, :3] @ joint.axis
            origin = joint_frame[:3, 3]
            # the new reference point: the joint origin, which for a prismatic joint
            # slides with link i along z
            target = origin if joint.revolute else origin + z * q[i]
            r = target - point
            # its acceleration as a point carried by the previous link ...
            accel = accel + np.cross(alpha, r) + np.cross(omega, np.cross(omega, r))
            if joint.revolute:
                alpha = alpha + z * qdd[i] + np.cross(omega, z * dq[i])
                omega = omega + z * dq[i]
            else:  # ... plus its sliding: Coriolis and relative acceleration
                accel = accel + 2 * np.cross(omega, z * dq[i]) + z * qdd[i]
            point = target
            frame = joint_frame @ _motion(joint, q[i]) @ joint.after
            rotation = frame[:3, :3]
            com = frame[:3, :3] @ joint.com + frame[:3, 3]
            rc = com - point
            accel_com = accel + np.cross(alpha, rc) + np.cross(omega, np.cross(omega, rc))
            inertia = rotation @ joint.inertia @ rotation.T
            forces.append(joint.mass * accel_com)
            moments.append(inertia @ alpha + np.cross(omega, inertia @ omega))
            axes.append(z)
            origins.append(point)
            coms.append(com)
        tau = np.zeros(n)
        force = np.zeros(3)
        moment = np.zeros(3)  # about the origin of the joint below the current link
        child_point = None
        for i in reversed(range(n)):
            if child_point is not None:
                moment = moment + np.cross(child_point - origins[i], force)
            moment = moment + moments[i] + np.cross(coms[i] - origins[i], forces[i])
            force = force + forces[i]
            child_point = origins[i]
            tau[i] = axes[i] @ (moment if self.joints[i].revolute else force)
        tau += np.array([j.armature for j in self.joints]) * qdd
        return tau + self.friction_terms(dq) if friction else tau

    def inertia_matrix(self, q) -> np.ndarray:
        """M(q) column by column: M e_i = id(q, 0, e_i) - id(q, 0, 0), shape (n, n)."""
        n = self.nq
        zero = np.zeros(n)
        bias = self.inverse_dynamics(q, zero, zero)
        return np.column_stack([self.inverse_dynamics(q, zero, np.eye(n)[i]) - bias for i in range(n)])

    def nonlinear_terms(self, q, dq) -> np.ndarray:
        """N(q, dq) = id(q, dq, 0), shape (n,)."""
        return self.inverse_dynamics(q, dq, np.zeros(self.nq))

    def gravity_terms(self, q) -> np.ndarray:
        """G(q) = id(q, 0, 0), shape (n,)."""
        zero = np.zeros(self.nq)
        return self.inverse_dynamics(q, zero, zero)

    def friction_terms(self, dq) -> np.ndarray:
        """F(dq) = Fv dq + Fc sign(dq), shape (n,)."""
        return np.array([j.viscous * dq[i] + j.coulomb * np.sign(dq[i]) for i, j in enumerate(self.joints)])

    def forward_dynamics(self, q, dq, tau) -> np.ndarray:
        """qdd = M^-1 (tau - N), with M from columns of inverse dynamics."""
        return np.linalg.solve(self.inertia_matrix(q), np.asarray(tau) - self.nonlinear_terms(q, dq))
