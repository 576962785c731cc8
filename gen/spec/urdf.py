"""Spec, URDF: read a URDF, select a serial chain and return a RobotSpec.

The chain runs from ``--base`` to ``--tip``. Every moving joint on it becomes a joint of
the spec; fixed joints, and joints locked with ``--lock NAME=VALUE`` (by default every
joint off the chain, such as a gripper's fingers, locked at 0), are merged: their links
become part of the body of the nearest moving joint above them, with masses, centres of
mass and inertias combined exactly (parallel-axis theorem), and their transforms fold
into the next moving joint's origin. Meshes and everything else irrelevant to dynamics
are ignored. ``<dynamics damping friction>`` become the viscous and Coulomb coefficients.

Angles within ANGLE_SNAP (30 ulps) of a multiple of pi/2 are taken as that multiple
exactly, so that cos(pi/2) is 0 rather than 6e-17 and the derivation carries no dead terms.
"""

from __future__ import annotations

import hashlib
import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sympy as sp

from ctgen.common.errors import SpecError
from ctgen.common.geometry import (
    homogeneous,
    rotation_about,
    rotation_rpy,
    translation,
    unit,
)
from ctgen.spec.expressions import number_to_sympy
from ctgen.spec.types import (
    ROBOT_NAME,
    ChainSelection,
    JointSpec,
    RobotSpec,
    inertia_problem,
)

#: URDF angles this close to k pi/2 (rad), some 30 ulps, are snapped to it: a file that
#: prints pi/2 to double precision (1.5707963267948966) means it exactly, and the exact
#: angle lets the derivation drop terms multiplied by cos(pi/2) = 6e-17. Shorter prints
#: (1.57079632679, 5e-12 off) are kept as written: snapping them moved UR5 torques by
#: 3e-10 relative to Pinocchio, which reads the file literally.
ANGLE_SNAP = 1e-14
#: URDF does not say where gravity points; this is ROS's and Pinocchio's convention (m/s^2, -z).
URDF_GRAVITY = -9.81
MOVING = ("revolute", "continuous", "prismatic")
UNSUPPORTED = ("floating", "planar")


@dataclass(frozen=True)
class _Inertial:
    mass: float
    com: np.ndarray  # (3,), in the link frame
    inertia: np.ndarray  # (3, 3), about com, link frame axes


@dataclass(frozen=True)
class _Joint:
    name: str
    type: str
    parent: str
    child: str
    origin: sp.Matrix  # (4, 4)
    axis: tuple
    lower: float | None
    upper: float | None
    effort: float | None
    velocity: float | None
    damping: float
    friction: float


def robot_name(text: str) -> str:
    """A URDF ``<robot name>`` as a C identifier: lower case, other characters as ``_``."""
    name = re.sub(r"[^a-z0-9_]", "_", text.lower())
    return name if re.match(r"^[a-z]", name) else f"r_{name}"


def snap_angle(value: float) -> sp.Expr:
    """Exact k pi/2 when ``value`` is within ANGLE_SNAP of it, else the float itself."""
    quarter = round(value / (math.pi / 2))
    if abs(value - quarter * math.pi / 2) < ANGLE_SNAP:
        return sp.pi * quarter / 2
    return number_to_sympy(value)


class _Reader:
    """Parses the elements of one URDF file; every error names the file and the element."""

    def __init__(self, source: str, root: ET.Element):
        self.source = source
        self.root = root

    def fail(self, where: str, problem: str):
        raise SpecError(self.source, where, problem)

    def numbers(self, element: ET.Element | None, attribute: str, where: str, default: str) -> list[float]:
        text = default if element is None else element.get(attribute, default)
        try:
            values = [float(v) for v in text.split()]
        except ValueError:
            self.fail(f"{where}@{attribute}", f"not a list of numbers: {text!r}")
        if not all(math.isfinite(v) for v in values):
            self.fail(f"{where}@{attribute}", f"must be finite, got {text!r}")
        return values

    def number(self, element: ET.Element | None, attribute: str, where: str, default: float | None) -> float | None:
        if element is None or element.get(attribute) is None:
            return default
        values = self.numbers(element, attribute, where, "")
        if len(values) != 1:
            self.fail(f"{where}@{attribute}", "must be one number")
        return values[0]

    def origin(self, element: ET.Element | None, where: str) -> sp.Matrix:
        """Trans(xyz) Rot(rpy) of an ``<origin>`` element (identity when absent)."""
        xyz = self.numbers(element, "xyz", f"{where}.origin", "0 0 0")
        rpy = self.numbers(element, "rpy", f"{where}.origin", "0 0 0")
        if len(xyz) != 3 or len(rpy) != 3:
            self.fail(f"{where}.origin", "xyz and rpy need 3 numbers each")
        return translation(*(number_to_sympy(v) for v in xyz)) * homogeneous(
            rotation_rpy(*(snap_angle(v) for v in rpy)))

    def inertial(self, link: ET.Element) -> _Inertial | None:
        element = link.find("inertial")
        if element is None:
            return None
        where = f"link[{link.get('name')}].inertial"
        mass = self.number(element.find("mass"), "value", f"{where}.mass", None)
        if mass is None:
            self.fail(f"{where}.mass", "missing")
        if mass < 0:
            self.fail(f"{where}.mass", f"must be >= 0, got {mass}")
        frame = np.array(self.origin(element.find("origin"), where).evalf(), dtype=float)
        i = element.find("inertia")
        if i is None:
            self.fail(f"{where}.inertia", "missing")
        get = {k: self.number(i, k, f"{where}.inertia", 0.0) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
        local = np.array([[get["ixx"], get["ixy"], get["ixz"]],
                          [get["ixy"], get["iyy"], get["iyz"]],
                          [get["ixz"], get["iyz"], get["izz"]]])
        problem = inertia_problem(local)
        if problem:
            self.fail(f"{where}.inertia", problem)
        R = frame[:3, :3]
        return _Inertial(mass, frame[:3, 3], R @ local @ R.T)

    def joint(self, element: ET.Element, friction: bool) -> _Joint:
        name = element.get("name")
        where = f"joint[{name}]"
        kind = element.get("type")
        if kind in UNSUPPORTED:
            self.fail(where, f"{kind} joints are not supported (serial chains of revolute and prismatic joints)")
        if kind not in (*MOVING, "fixed"):
            self.fail(f"{where}@type", f"unknown joint type {kind!r}")
        parent, child = element.find("parent"), element.find("child")
        if parent is None or child is None:
            self.fail(where, "needs a <parent link> and a <child link>")
        axis = self.numbers(element.find("axis"), "xyz", f"{where}.axis", "1 0 0")
        if len(axis) != 3:
            self.fail(f"{where}.axis@xyz", "needs 3 numbers")
        if kind != "fixed" and math.sqrt(sum(a * a for a in axis)) < 1e-12:
            self.fail(f"{where}.axis@xyz", "has zero length")
        limit, dynamics = element.find("limit"), element.find("dynamics")
        damping = self.number(dynamics, "damping", f"{where}.dynamics", 0.0)
        coulomb = self.number(dynamics, "friction", f"{where}.dynamics", 0.0)
        if damping < 0 or coulomb < 0:
            self.fail(f"{where}.dynamics", "damping and friction must be >= 0")
        lower = self.number(limit, "lower", f"{where}.limit", None)
        upper = self.number(limit, "upper", f"{where}.limit", None)
        if kind == "continuous":
            lower = upper = None
        return _Joint(
            name=name, type=kind, parent=parent.get("link"), child=child.get("link"),
            origin=self.origin(element.find("origin"), where), axis=tuple(axis),
            lower=lower, upper=upper,
            effort=self.number(limit, "effort", f"{where}.limit", None),
            velocity=self.number(limit, "velocity", f"{where}.limit", None),
            damping=damping if friction else 0.0, friction=coulomb if friction else 0.0,
        )


def _combine(parts: list[tuple[_Inertial, np.ndarray]]) -> _Inertial | None:
    """One rigid body from inertials given with their 4x4 poses in a common frame."""
    parts = [(p, T) for p, T in parts if p is not None]
    if not parts:
        return None
    mass = sum(p.mass for p, _ in parts)
    coms = [T[:3, :3] @ p.com + T[:3, 3] for p, T in parts]
    com = sum(p.mass * c for (p, _), c in zip(parts, coms)) / mass if mass > 0 else np.zeros(3)
    inertia = np.zeros((3, 3))
    for (p, T), c in zip(parts, coms):
        R = T[:3, :3]
        d = c - com
        inertia += R @ p.inertia @ R.T + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return _Inertial(mass, com, inertia)


def _numeric(matrix: sp.Matrix) -> np.ndarray:
    return np.array(matrix.evalf(), dtype=float)


def parse(data: bytes, source: str, selection: ChainSelection = ChainSelection(), name: str | None = None) -> RobotSpec:
    """Turn URDF bytes into a RobotSpec for the selected chain.

    Parameters
    ----------
    data : bytes
        The URDF document.
    source : str
        Its path, for messages.
    selection : ChainSelection
    name : str, optional
        Overrides the robot name.
    """
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise SpecError(source, "", f"malformed XML: {exc}") from None
    if root.tag != "robot":
        raise SpecError(source, "", f"not a URDF: the root element is <{root.tag}>, not <robot>")
    reader = _Reader(source, root)
    links = {link.get("name"): link for link in root.findall("link")}
    joints = [reader.joint(j, selection.friction) for j in root.findall("joint")]
    by_child: dict[str, _Joint] = {}
    for j in joints:
        for end in (j.parent, j.child):
            if end not in links:
                reader.fail(f"joint[{j.name}]", f"refers to a link {end!r} that is not defined")
        if j.child in by_child:
            reader.fail(f"link[{j.child}]", "has two parent joints: closed kinematic loops are not supported")
        by_child[j.child] = j
    children: dict[str, list[_Joint]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j)
    roots = [name_ for name_ in links if name_ not in by_child]
    if len(roots) != 1:
        reader.fail("", f"expected one root link, found {sorted(roots)}")
    base = selection.base or roots[0]
    if base not in links:
        reader.fail("--base", f"no link named {base!r}")
    for locked in selection.locks:
        if locked not in {j.name for j in joints}:
            reader.fail("--lock", f"no joint named {locked!r}")

    def moving_paths(link: str) -> list[tuple[tuple, str]]:
        """(moving, unlocked joints from link down, leaf) for every leaf below link."""
        below = children.get(link, [])
        if not below:
            return [((), link)]
        out = []
        for j in below:
            step = (j.name,) if j.type in MOVING and j.name not in selection.locks else ()
            out += [(step + p, leaf) for p, leaf in moving_paths(j.child)]
        return out

    tip = selection.tip
    if tip is None:
        # the longest chain of moving joints; leaves that differ only by fixed frames
        # (tool0, ee_link) share one chain and are equally good tips
        paths = moving_paths(base)
        longest = max(len(p) for p, _ in paths)
        chains = {p for p, _ in paths if len(p) == longest}
        if len(chains) > 1:
            leaves = ", ".join(sorted(leaf for _, leaf in paths))
            reader.fail("--tip", f"several chains have {longest} moving joints; choose one with --tip "
                                 f"(leaves: {leaves})")
        tip = sorted(leaf for p, leaf in paths if p in chains)[0]
    if tip not in links:
        reader.fail("--tip", f"no link named {tip!r}")
    path = []  # joints from base to tip
    link = tip
    while link != base:
        if link not in by_child:
            reader.fail("--tip", f"link {tip!r} is not below the base {base!r}")
        path.append(by_child[link])
        link = by_child[link].parent
    path.reverse()
    on_chain = {j.name for j in path}
    moving = [j for j in path if j.type in MOVING and j.name not in selection.locks]
    if not moving:
        reader.fail("--tip", f"no moving joint between {base!r} and {tip!r}")

    def rigid_transform(j: _Joint) -> sp.Matrix:
        """A fixed or locked joint as the constant transform parent -> child."""
        value = selection.locks.get(j.name, 0.0)
        if j.type == "fixed":
            return j.origin
        motion_axis = unit(sp.Matrix([number_to_sympy(a) for a in j.axis]))
        if j.type == "prismatic":
            return j.origin * translation(*(motion_axis * number_to_sympy(value)))
        return j.origin * homogeneous(rotation_about(motion_axis, snap_angle(value)))

    def attached(link: str, pose: np.ndarray) -> list[tuple[_Inertial, np.ndarray]]:
        """Inertials of ``link`` and everything rigidly attached below it (off the moving chain)."""
        parts = [(reader.inertial(links[link]), pose)]
        for j in children.get(link, []):
            if j.name in on_chain and j.type in MOVING and j.name not in selection.locks:
                continue  # the chain's next moving joint starts a new body
            if j.type in UNSUPPORTED:
                reader.fail(f"joint[{j.name}]", f"{j.type} joints are not supported")
            parts += attached(j.child, pose @ _numeric(rigid_transform(j)))
        return parts

    out = []
    before = sp.eye(4)  # from the previous moving joint's child frame to the next joint's origin
    for j in path:
        if j not in moving:
            before = before * rigid_transform(j)
            continue
        body = _combine(attached(j.child, np.eye(4)))
        where = f"joint[{j.name}]"
        if body is None:
            reader.fail(f"link[{j.child}]", f"moves with {where} but no link of its body has an <inertial>")
        out.append(JointSpec(
            name=j.name, type="prismatic" if j.type == "prismatic" else "revolute", placement="matrix",
            dh=None, origin_xyz=None, origin_rpy=None,
            axis=tuple(number_to_sympy(a) for a in j.axis),
            mass=number_to_sympy(body.mass), com=tuple(number_to_sympy(float(c)) for c in body.com),
            inertia=sp.Matrix(3, 3, [number_to_sympy(float(v)) for v in body.inertia.ravel()]),
            viscous=number_to_sympy(j.damping), coulomb=number_to_sympy(j.friction),
            armature=sp.Integer(0), origin_matrix=before * j.origin,
            lower=j.lower, upper=j.upper, effort=j.effort, velocity=j.velocity,
        ))
        before = sp.eye(4)
    digest = hashlib.sha256(data + selection.describe().encode()).hexdigest()
    identifier = name if name is not None else robot_name(root.get("name", "robot"))
    if not ROBOT_NAME.match(identifier):
        raise SpecError(source, "name", f"must be a lower-case C identifier, got {identifier!r}")
    return RobotSpec(
        name=identifier,
        description=f"{root.get('name')} from {Path(source).name}, chain {base} -> {tip}",
        source=source, digest=digest, reference=source, parameters=(), symbols={},
        gravity=(sp.Integer(0), sp.Integer(0), number_to_sympy(URDF_GRAVITY)), joints=tuple(out),
        load_options=selection.options(),
    )


def load(path: str, selection: ChainSelection = ChainSelection(), name: str | None = None) -> RobotSpec:
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise SpecError(path, "", f"cannot read URDF: {exc.strerror}") from None
    return parse(data, path, selection, name)
