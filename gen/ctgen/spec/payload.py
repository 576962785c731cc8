"""Spec, payload: a rigid payload bolted to one body of a chain, merged into that body's
inertial parameters.

A payload is a mass, its centre of mass and its inertia about that centre, all in the frame
of the body it is attached to (the frame that body's ``com`` and ``inertia`` are given in:
for URDF and ``origin`` specs the frame of the joint that moves it, Pinocchio's frame of
that body; for DH specs the link frame i). Its ten numbers become spec parameters named
:data:`PAYLOAD_PARAMETERS` (``payload_mass``, ``payload_cx``, ...), so that
``--symbolic-params`` makes them entries of ``p`` and one generated library serves any
payload at run time; without it they are compiled in like every other parameter.

The merge is exact (parallel-axis theorem in sympy): with the body's m, c, I_c and the
payload's m_p, c_p, I_p,

    m' = m + m_p,    c' = c + m_p / m' (c_p - c),
    I' = I_c + I_p + mu (|d|^2 E - d d^T),    d = c_p - c,    mu = m m_p / m',

I' about the merged centre c'. A body whose mass is exactly 0 takes the payload's centre
(no division). Otherwise, with symbolic parameters, m + m_p must stay positive at run time.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, replace

import numpy as np
import sympy as sp

from ctgen.common.errors import SpecError
from ctgen.common.text import quoted
from ctgen.spec.expressions import magnitude_problem
from ctgen.spec.types import JointSpec, RobotSpec, inertia_problem

#: The payload's numbers in the order of ``--payload MASS,CX,CY,CZ,IXX,IYY,IZZ,IXY,IXZ,IYZ``.
PAYLOAD_FIELDS = ("mass", "cx", "cy", "cz", "ixx", "iyy", "izz", "ixy", "ixz", "iyz")
#: The spec parameters a payload adds, one per field, in that order.
PAYLOAD_PARAMETERS = tuple(f"payload_{name}" for name in PAYLOAD_FIELDS)
#: Where a payload's body is named when it is not ``<field>.link`` (the TOML table's key):
#: the command line gives it as an option of its own.
LINK_FIELDS = {"--payload": "--payload-link"}
#: How many numbers ``--payload`` takes: the mass; mass and centre; all ten.
PAYLOAD_COUNTS = (1, 4, 10)


@dataclass(frozen=True)
class Payload:
    """A rigid payload: SI units, in the frame of the body it is attached to.

    Attributes
    ----------
    mass : float
        kg, >= 0.
    com : tuple of 3 float
        Centre of mass in the body's frame (m).
    inertia : tuple of 6 float
        ``(ixx, iyy, izz, ixy, ixz, iyz)`` about the payload's own centre of mass, body-frame
        axes (kg m^2); positive semi-definite, principal moments within the triangle inequality.
    link : str or None
        The body: a joint's name (the body that joint moves) or, for a URDF, the name of that
        joint's child link; None for the last moving body.
    """

    mass: float
    com: tuple = (0.0, 0.0, 0.0)
    inertia: tuple = (0.0,) * 6
    link: str | None = None

    @classmethod
    def from_values(cls, values, link: str | None = None) -> Payload:
        """A payload from 1, 4 or 10 numbers in :data:`PAYLOAD_FIELDS` order (missing ones 0).

        Raises
        ------
        ValueError
            For another count.
        """
        values = [float(v) for v in values]
        if len(values) not in PAYLOAD_COUNTS:
            raise ValueError(f"expected 1, 4 or 10 numbers (MASS[,CX,CY,CZ[,IXX,IYY,IZZ,IXY,IXZ,IYZ]]), "
                             f"got {len(values)}")
        values += [0.0] * (len(PAYLOAD_FIELDS) - len(values))
        return cls(values[0], tuple(values[1:4]), tuple(values[4:]), link)

    @property
    def values(self) -> tuple:
        """The ten numbers in :data:`PAYLOAD_FIELDS` order."""
        return (float(self.mass), *map(float, self.com), *map(float, self.inertia))

    @property
    def inertia_matrix(self) -> np.ndarray:
        """The inertia as a symmetric (3, 3) array (kg m^2)."""
        ixx, iyy, izz, ixy, ixz, iyz = self.inertia
        return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], dtype=float)

    def option(self) -> str:
        """The ``--payload`` value that gives this payload (shortest form, round-trip numbers)."""
        values = self.values
        count = next(n for n in PAYLOAD_COUNTS if not any(values[n:]))
        return ",".join(repr(v) for v in values[:count])

    def problem(self) -> tuple[str, str] | None:
        """(field, problem) for a payload no body can carry, or None: every number finite and
        in range, the mass >= 0, the inertia physical (as for links)."""
        for name, value in zip(PAYLOAD_FIELDS, self.values):
            problem = magnitude_problem(value)
            if problem:
                return name, problem
        if self.mass < 0:
            return "mass", f"must be >= 0, got {self.mass!r}"
        problem = inertia_problem(self.inertia_matrix)
        if problem:
            return "inertia", problem
        return None


def inertia_tensor(ixx, iyy, izz, ixy, ixz, iyz) -> sp.Matrix:
    """The symmetric (3, 3) inertia of six entries in PAYLOAD_FIELDS' order (symbols or
    numbers), as a payload's, a controller model's and a URDF arm's parameters give them."""
    return sp.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def parse_option(text: str) -> Payload:
    """``MASS[,CX,CY,CZ[,IXX,IYY,IZZ,IXY,IXZ,IYZ]]`` (the ``--payload`` syntax) -> Payload.

    Raises
    ------
    ValueError
        With a one-line reason.
    """
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"not a comma-separated list of numbers: {quoted(text)}") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"non-finite value in {quoted(text)}")
    return Payload.from_values(values)


def body_index(spec: RobotSpec, link: str | None) -> int | None:
    """Index of the joint whose body ``link`` names (a joint name, or a URDF child link's
    name); the last joint for None; None when nothing is called so."""
    if link is None:
        return spec.nq - 1
    for i, joint in enumerate(spec.joints):
        if link in (joint.name, joint.link):
            return i
    return None


def merged_body(joint: JointSpec, mass: sp.Expr, com: sp.Matrix, inertia: sp.Matrix) -> JointSpec:
    """``joint`` with a payload (sympy mass, (3, 1) centre, (3, 3) inertia about that centre,
    in the body's frame) merged into its body, exactly (module docstring)."""
    m, c = joint.mass, sp.Matrix(joint.com)
    total = m + mass
    if m == 0:
        return replace(joint, mass=total, com=tuple(com), inertia=joint.inertia + inertia)
    d = com - c
    reduced = m * mass / total
    merged_com = c + (mass / total) * d
    merged_inertia = joint.inertia + inertia + reduced * ((d.T * d)[0, 0] * sp.eye(3) - d * d.T)
    return replace(joint, mass=total, com=tuple(merged_com), inertia=merged_inertia)


def attach(spec: RobotSpec, payload: Payload, source: str, field: str, options: tuple = ()) -> RobotSpec:
    """``spec`` with ``payload`` merged into the body it names, its numbers added as the
    parameters :data:`PAYLOAD_PARAMETERS`.

    Parameters
    ----------
    spec : RobotSpec
        A chain (not an explicit-dynamics spec) without a payload.
    payload : Payload
    source, field : str
        Where the payload was given, for messages (the spec file and ``payload``, or
        ``--payload``).
    options : tuple of str
        Command-line options that give the payload (recorded in ``load_options`` for the
        banner's regenerate command); empty for a ``[payload]`` in the spec file.

    Raises
    ------
    SpecError
        For an explicit-dynamics spec, an unknown link, a payload parameter name the spec
        already uses, or a payload that is not physical.
    """
    if spec.explicit is not None:
        raise SpecError(source, field, "a payload needs a chain; an explicit-dynamics spec has no bodies "
                                       "(write the payload into its [dynamics])")
    problem = payload.problem()
    if problem:
        raise SpecError(source, f"{field}.{problem[0]}", problem[1])
    index = body_index(spec, payload.link)
    if index is None:
        known = ", ".join(dict.fromkeys(n for j in spec.joints for n in (j.name, j.link) if n))
        raise SpecError(source, LINK_FIELDS.get(field, f"{field}.link"), f"no moving body named {quoted(payload.link)} "
                                                 f"(known: {quoted(known, 400)})")
    taken = [name for name in PAYLOAD_PARAMETERS if name in spec.symbols]
    if taken:
        raise SpecError(source, f"parameters.{taken[0]}",
                        f"{taken[0]!r} is the name of a payload parameter; rename the parameter")
    symbols = {name: sp.Symbol(name, real=True) for name in PAYLOAD_PARAMETERS}
    s = [symbols[name] for name in PAYLOAD_PARAMETERS]
    inertia = inertia_tensor(*s[4:10])
    joints = list(spec.joints)
    joints[index] = merged_body(joints[index], s[0], sp.Matrix(s[1:4]), inertia)
    link = joints[index].name
    payload = replace(payload, link=link)
    return replace(
        spec,
        joints=tuple(joints),
        parameters=spec.parameters + tuple(zip(PAYLOAD_PARAMETERS, payload.values)),
        symbols={**spec.symbols, **symbols},
        digest=digest_with_payload(spec.digest, payload),
        load_options=spec.load_options + tuple(options),
        payload=payload,
    )


def digest_with_payload(digest: str, payload: Payload) -> str:
    """The digest of a spec (``digest`` without its payload) with ``payload`` attached
    (its ``link`` resolved to a joint's name): a second reader of the spec's file
    (ctgen.codegen.mjcf) checks the file against it."""
    return hashlib.sha256((digest + f"payload {payload.link} {payload.option()}").encode()).hexdigest()


def zero_payload(spec: RobotSpec) -> Payload:
    """A payload of nominal zero on the last body, so that a plant payload can be set at
    run time on a spec that has none (``simulate --plant-payload``)."""
    return Payload(0.0, link=spec.joints[-1].name)
