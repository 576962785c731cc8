"""Dynamics, inertial parameters: a URDF arm's inertial numbers as spec parameters, the
standard parameters theta of the regressor, so that ``--symbolic-params`` gives a URDF arm
a runtime ``p`` and identified or adapted numbers reach the generated C without
regenerating.

A URDF names no parameters: every mass, centre of mass and inertia is a number. Here each
body's ten numbers become the ten entries of theta that :mod:`ctgen.dynamics.regressor`
gives it, ``[m, m cx, m cy, m cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`` (mass, first moment and
inertia about the origin of the frame of the joint that moves the body), and each joint's
viscous friction, Coulomb friction and armature three more, in the regressor's column
order: p = theta, so an estimate of theta (``ctgen identify``) is a p. The names are the
body's link and the joint's name with the field (:func:`parameter_names`):
``upper_arm_link_m``, ``upper_arm_link_mx``, ..., ``elbow_joint_fv``; a link or joint name
that is not an identifier gives every name the index form ``body3_m``, ``joint3_fv``
(1-based).

The torque is linear in theta, and so is the generated code's use of it: the recursive
algorithms read the mass, the first moment and the inertia about the joint frame's origin
(:func:`ctgen.dynamics.newton_euler.joint_frame_standard`), which are the new symbols
themselves (the body's centre h/m and its inertia about that centre are written so that the
parallel-axis terms cancel exactly in sympy; :func:`with_inertial_parameters` checks it), so
no division by a mass reaches the C. A payload (ctgen.spec.payload) stays a payload of its own
parameters on top: the body that carries it has the arm's own theta as symbols, the payload's
standard parameters added.
"""

from __future__ import annotations

import hashlib
from dataclasses import replace

import sympy as sp

from ctgen.common.errors import SpecError
from ctgen.dynamics.chain import chain_from_spec
from ctgen.dynamics.regressor import BODY_FIELDS, INERTIA_ENTRIES, JOINT_FIELDS, standard_parameters, standard_values
from ctgen.spec.payload import PAYLOAD_PARAMETERS, body_index, inertia_tensor
from ctgen.spec.types import RobotSpec, parameter_name_problem

#: Placements whose link frame is the joint frame (no transform B after the motion), the
#: frame theta is in: a URDF's (``matrix``) and ``origin``.
JOINT_FRAME_PLACEMENTS = ("matrix", "origin")


def is_urdf_arm(spec: RobotSpec) -> bool:
    """Whether ``spec`` is a URDF chain, whose inertial numbers name no parameters."""
    return spec.selection is not None and spec.explicit is None


def _prefixes(spec: RobotSpec, named: bool) -> tuple[list, list]:
    if named:
        return [j.link or j.name for j in spec.joints], [j.name for j in spec.joints]
    return [f"body{i + 1}" for i in range(spec.nq)], [f"joint{i + 1}" for i in range(spec.nq)]


def _names(bodies: list, joints: list) -> list[str]:
    return ([f"{b}_{field}" for b in bodies for field in BODY_FIELDS]
            + [f"{j}_{field}" for j in joints for field in JOINT_FIELDS])


def _usable(names: list, spec: RobotSpec) -> bool:
    """Each name one a spec parameter may have (parameter_name_problem), and none another
    name or a parameter of the spec already is."""
    return (len(set(names)) == len(names) and not set(names) & set(spec.symbols)
            and all(parameter_name_problem(n) is None for n in names))


def parameter_names(spec: RobotSpec) -> tuple[str, ...]:
    """theta's entries as parameter names, in the regressor's column order: per body
    ``<link>_<field>`` for the fields of ctgen.dynamics.regressor.BODY_FIELDS, then per
    joint ``<joint>_<field>`` for JOINT_FIELDS; ``body<i>_...``/``joint<i>_...`` for all
    when a link's or joint's name would not make an identifier unique among them."""
    names = _names(*_prefixes(spec, named=True))
    return tuple(names if _usable(names, spec) else _names(*_prefixes(spec, named=False)))


def _payload_standard(spec: RobotSpec) -> list:
    """The payload's ten standard parameters in its parameters' symbols, in the order of
    BODY_FIELDS: m_p, m_p c_p, I_p + m_p (|c_p|^2 E - c_p c_p^T) about the body frame's origin."""
    s = [spec.symbols[name] for name in PAYLOAD_PARAMETERS]
    com = sp.Matrix(s[1:4])
    inertia = inertia_tensor(*s[4:10])
    origin = inertia + s[0] * (com.dot(com) * sp.eye(3) - com * com.T)
    return [s[0], *(s[0] * com), *(origin[r, c] for r, c in INERTIA_ENTRIES)]


def _body(standard: list) -> tuple:
    """Mass, centre of mass and inertia about it, in the joint frame, of a body whose ten
    standard parameters are given, written as joint_frame_standard inverts them: its
    parallel-axis term cancels the one here exactly."""
    mass, first_moment = standard[0], sp.Matrix(standard[1:4])
    origin = sp.zeros(3, 3)
    for value, (r, c) in zip(standard[4:], INERTIA_ENTRIES):
        origin[r, c] = origin[c, r] = value
    com = first_moment / mass
    return mass, tuple(com), origin - mass * (com.dot(com) * sp.eye(3) - com * com.T)


def with_inertial_parameters(spec: RobotSpec) -> RobotSpec:
    """``spec`` (a URDF arm) with theta as parameters (module docstring), appended to its
    own (a payload's), nominal values the URDF's numbers. The digest says so (the build
    cache's key; the banner's sha256 is then of the file and this change together).

    Raises
    ------
    SpecError
        For a spec that is not a URDF chain (a TOML spec names its own parameters).
    """
    if not is_urdf_arm(spec) or any(j.placement not in JOINT_FRAME_PLACEMENTS for j in spec.joints):
        raise SpecError(spec.source, "", "only a URDF arm's inertial numbers are made parameters "
                                         "(a TOML spec names its own)")
    names = parameter_names(spec)
    theta = [sp.Symbol(name, real=True) for name in names]
    payload = [0] * len(BODY_FIELDS) if spec.payload is None else _payload_standard(spec)
    carrier = None if spec.payload is None else body_index(spec, spec.payload.link)
    # the arm's own numbers: the spec's with the payload's at zero (a merged body less its payload)
    own = {**spec.parameter_values, **{spec.symbols[k]: 0 for k in PAYLOAD_PARAMETERS if k in spec.symbols}}
    nominal = standard_values(chain_from_spec(spec), own)
    width, friction = len(BODY_FIELDS), len(BODY_FIELDS) * spec.nq
    joints = []
    for i, joint in enumerate(spec.joints):
        body = theta[width * i:width * (i + 1)]
        if i == carrier:
            body = [a + b for a, b in zip(body, payload)]
        mass, com, inertia = _body(body)
        viscous, coulomb, armature = theta[friction + len(JOINT_FIELDS) * i:friction + len(JOINT_FIELDS) * (i + 1)]
        joints.append(replace(joint, mass=mass, com=com, inertia=inertia, viscous=viscous, coulomb=coulomb,
                              armature=armature))
    out = replace(spec, joints=tuple(joints),
                  parameters=spec.parameters + tuple(zip(names, map(float, nominal))),
                  symbols={**spec.symbols, **dict(zip(names, theta))},
                  digest=hashlib.sha256(f"{spec.digest} inertial parameters".encode()).hexdigest())
    expected = [t + (payload[k % width] if k // width == carrier and k < friction else 0) for k, t in enumerate(theta)]
    if standard_parameters(chain_from_spec(out)) != expected:
        raise AssertionError("the inertial parameters did not cancel to theta: a division would reach the C")
    return out
