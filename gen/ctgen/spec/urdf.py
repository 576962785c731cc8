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

from ctgen.common import files
from ctgen.common.errors import SpecError
from ctgen.common.geometry import (
    homogeneous,
    rotation_about,
    rotation_rpy,
    translation,
    unit,
)
from ctgen.common.text import identifier_problem, quoted, shown, text_problem
from ctgen.spec.expressions import magnitude_problem, number_to_sympy
from ctgen.spec.types import (
    MAX_SPEC_FILE_MB,
    ChainSelection,
    FrameSpec,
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
#: Links a URDF may have: whole humanoids in example-robot-data have about 100, and the
#: rigid bodies below a link are gathered recursively, well within Python's stack at this.
MAX_LINKS = 500
#: A number in a URDF attribute: a decimal as XML Schema's double writes it (what URDF
#: parsers in C++ read). Python's float() also takes '1_000', 'nan', 'infinity' and
#: non-ASCII digits, which other tools would read differently or not at all.
URDF_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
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
    """A URDF ``<robot name>`` as a C identifier: lower case, each run of other characters
    (underscores included) as one ``_``, none at either end, ``r_`` before a leading digit:
    ``"Panda (v2)"`` is ``panda_v2``. Empty when the name has no ASCII letter or digit."""
    name = re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_")
    return f"r_{name}" if name[:1].isdigit() else name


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

    def numbers(self, element: ET.Element | None, attribute: str, where: str, default: str,
                count: int | None = None) -> list[float]:
        """The numbers of a space-separated attribute (``count`` of them if given), each
        finite and in range (ctgen.spec.expressions.magnitude_problem)."""
        field = f"{where}@{attribute}"
        text = default if element is None else element.get(attribute, default)
        values = []
        for token in text.split():
            try:
                value = float(token)
            except ValueError:
                value = None
            if value is not None and not math.isfinite(value):
                self.fail(field, f"must be finite, got {quoted(text)}")
            if value is None or not URDF_NUMBER.fullmatch(token):
                self.fail(field, f"not a list of numbers: {quoted(text)}")
            problem = magnitude_problem(value)
            if problem:
                self.fail(field, problem)
            values.append(value)
        if count is not None and len(values) != count:
            self.fail(field, f"needs {count} numbers, got {len(values)}: {quoted(text)}")
        return values

    def number(self, element: ET.Element | None, attribute: str, where: str, default: float | None) -> float | None:
        if element is None or element.get(attribute) is None:
            return default
        values = self.numbers(element, attribute, where, "")
        if len(values) != 1:
            self.fail(f"{where}@{attribute}", f"must be one number, got {len(values)}")
        return values[0]

    def origin(self, element: ET.Element | None, where: str) -> sp.Matrix:
        """Trans(xyz) Rot(rpy) of an ``<origin>`` element (identity when absent)."""
        xyz = self.numbers(element, "xyz", f"{where}.origin", "0 0 0", count=3)
        rpy = self.numbers(element, "rpy", f"{where}.origin", "0 0 0", count=3)
        return translation(*(number_to_sympy(v) for v in xyz)) * homogeneous(
            rotation_rpy(*(snap_angle(v) for v in rpy)))

    def one(self, element: ET.Element | None, tag: str, where: str) -> ET.Element | None:
        """The ``<tag>`` child of ``element`` (None when absent or ``element`` is None),
        refused when there are several: which one counts differs between readers
        (urdfdom takes the first, MuJoCo refuses the file), so ctgen does not guess."""
        if element is None:
            return None
        found = element.findall(tag)
        if len(found) > 1:
            self.fail(f"{where}.{tag}", f"appears {len(found)} times; give one <{tag}>")
        return found[0] if found else None

    def names(self, tag: str) -> dict:
        """``{name: element}`` of every ``<link>`` or ``<joint>``, each with a usable name
        (ctgen.common.text.text_problem) that no other element of its kind has."""
        out = {}
        for index, element in enumerate(self.root.findall(tag)):
            name = element.get("name")
            if name is None:
                self.fail(tag, f"<{tag}> number {index + 1} (in file order) has no name attribute")
            problem = text_problem(name) or ("is empty" if not name else None)
            if problem:
                self.fail(f"{tag}@name", f"<{tag}> number {index + 1} (in file order): {problem}")
            if name in out:
                self.fail(f"{tag}[{shown(name)}]", f"two <{tag}> elements are named {quoted(name)}")
            out[name] = element
        return out

    def inertial(self, link: ET.Element) -> _Inertial | None:
        element = self.one(link, "inertial", f"link[{shown(link.get('name'))}]")
        if element is None:
            return None
        where = f"link[{shown(link.get('name'))}].inertial"
        mass = self.number(self.one(element, "mass", where), "value", f"{where}.mass", None)
        if mass is None:
            self.fail(f"{where}.mass", "missing")
        if mass < 0:
            self.fail(f"{where}.mass", f"must be >= 0, got {mass}")
        frame = np.array(self.origin(self.one(element, "origin", where), where).evalf(), dtype=float)
        i = self.one(element, "inertia", where)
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
        where = f"joint[{shown(name)}]"
        kind = element.get("type")
        if kind in UNSUPPORTED:
            self.fail(where, f"{kind} joints are not supported (serial chains of revolute and prismatic joints)")
        if kind not in (*MOVING, "fixed"):
            self.fail(f"{where}@type", f"unknown joint type {quoted(kind)}")
        parent, child = self.one(element, "parent", where), self.one(element, "child", where)
        if parent is None or child is None or parent.get("link") is None or child.get("link") is None:
            self.fail(where, "needs a <parent link> and a <child link>")
        axis = self.numbers(self.one(element, "axis", where), "xyz", f"{where}.axis", "1 0 0")
        if len(axis) != 3:
            self.fail(f"{where}.axis@xyz", "needs 3 numbers")
        if kind != "fixed" and math.sqrt(sum(a * a for a in axis)) < 1e-12:
            self.fail(f"{where}.axis@xyz", "has zero length")
        limit, dynamics = self.one(element, "limit", where), self.one(element, "dynamics", where)
        damping = self.number(dynamics, "damping", f"{where}.dynamics", 0.0)
        coulomb = self.number(dynamics, "friction", f"{where}.dynamics", 0.0)
        if damping < 0 or coulomb < 0:
            self.fail(f"{where}.dynamics", "damping and friction must be >= 0")
        lower = self.number(limit, "lower", f"{where}.limit", None)
        upper = self.number(limit, "upper", f"{where}.limit", None)
        if kind == "continuous":
            lower = upper = None
        if lower is not None and upper is not None and lower > upper:
            self.fail(f"{where}.limit", f"lower {lower:g} is above upper {upper:g}")
        return _Joint(
            name=name, type=kind, parent=parent.get("link"), child=child.get("link"),
            origin=self.origin(self.one(element, "origin", where), where), axis=tuple(axis),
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


def read_xml(data: bytes, source: str) -> ET.Element:
    """The ``<robot>`` element of URDF bytes, by the one parser ctgen reads URDFs with
    (ElementTree: no external entities or DTDs are fetched); SpecError when the bytes are
    not XML or not a URDF. ctgen.codegen.mjcf reads the file again through this."""
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise SpecError(source, "", f"malformed XML: {exc}") from None
    if root.tag != "robot":
        raise SpecError(source, "", f"not a URDF: the root element is <{root.tag}>, not <robot>")
    return root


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
    root = read_xml(data, source)
    reader = _Reader(source, root)
    robot_label = root.get("name")
    if robot_label is None:
        if name is None:
            reader.fail("robot@name", "missing; give the <robot> a name, or choose one with --name")
        robot_label = name
    problem = text_problem(robot_label)
    if problem:
        reader.fail("robot@name", problem)
    links = reader.names("link")
    joints = [reader.joint(j, selection.friction) for j in reader.names("joint").values()]
    by_child: dict[str, _Joint] = {}
    for j in joints:
        for end in (j.parent, j.child):
            if end not in links:
                reader.fail(f"joint[{shown(j.name)}]", f"refers to a link {quoted(end)} that is not defined")
        if j.child in by_child:
            reader.fail(f"link[{shown(j.child)}]", "has two parent joints: closed kinematic loops are not supported")
        by_child[j.child] = j
    children: dict[str, list[_Joint]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j)
    if len(links) > MAX_LINKS:
        reader.fail("", f"has {len(links)} links, more than the {MAX_LINKS} ctgen reads (an arm has tens)")
    roots = [name_ for name_ in links if name_ not in by_child]
    if len(roots) != 1:
        reader.fail("", f"expected one root link, found {len(roots)}: {quoted(', '.join(sorted(roots)))}")
    # One parent per link: a link that does not lead up to the root lies on a closed loop.
    reaches_root = {roots[0]}
    for start in links:
        trail = []
        link = start
        while link not in reaches_root:
            if link in trail:
                loop = trail[trail.index(link):]
                reader.fail(f"link[{shown(link)}]", f"lies on a closed kinematic loop ({quoted(' -> '.join(loop))}), "
                                                    "which is not supported")
            trail.append(link)
            link = by_child[link].parent
        reaches_root.update(trail)
    base = selection.base or roots[0]
    if base not in links:
        reader.fail("--base", f"no link named {quoted(base)}")
    for locked in selection.locks:
        if locked not in {j.name for j in joints}:
            reader.fail("--lock", f"no joint named {quoted(locked)}")

    def moving_paths(link: str) -> list[tuple[tuple, str]]:
        """(moving, unlocked joints from link down, leaf) for every leaf below link; a walk
        with its own stack, so a deep tree cannot exhaust Python's."""
        out, stack = [], [(link, ())]
        while stack:
            here, steps = stack.pop()
            below = children.get(here, [])
            if not below:
                out.append((steps, here))
            for j in reversed(below):
                step = (j.name,) if j.type in MOVING and j.name not in selection.locks else ()
                stack.append((j.child, steps + step))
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
                                 f"(leaves: {quoted(leaves, 400)})")
        tip = sorted(leaf for p, leaf in paths if p in chains)[0]
    if tip not in links:
        reader.fail("--tip", f"no link named {quoted(tip)}")
    path = []  # joints from base to tip
    link = tip
    while link != base:
        if link not in by_child:
            reader.fail("--tip", f"link {quoted(tip)} is not below the base {quoted(base)}")
        path.append(by_child[link])
        link = by_child[link].parent
    path.reverse()
    on_chain = {j.name for j in path}
    moving = [j for j in path if j.type in MOVING and j.name not in selection.locks]
    if not moving:
        reader.fail("--tip", f"no moving joint between {quoted(base)} and {quoted(tip)}")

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
                reader.fail(f"joint[{shown(j.name)}]", f"{j.type} joints are not supported")
            parts += attached(j.child, pose @ _numeric(rigid_transform(j)))
        return parts

    out = []
    before = sp.eye(4)  # from the previous moving joint's child frame to the next joint's origin
    for j in path:
        if j not in moving:
            before = before * rigid_transform(j)
            continue
        try:
            with np.errstate(over="raise", invalid="raise", divide="raise"):
                body = _combine(attached(j.child, np.eye(4)))
        except FloatingPointError as exc:
            reader.fail(f"link[{shown(j.child)}].inertial", f"merging the inertials of its body overflows ({exc})")
        where = f"joint[{shown(j.name)}]"
        if body is None:
            reader.fail(f"link[{shown(j.child)}]", f"moves with {where} but no link of its body has an <inertial>")
        for quantity, entries in (("mass", [body.mass]), ("com", body.com), ("inertia", body.inertia.ravel())):
            problem = next(filter(None, (magnitude_problem(float(v)) for v in entries)), None)
            if problem:
                reader.fail(f"link[{shown(j.child)}].inertial", f"the merged body's {quantity} {problem}")
        out.append(JointSpec(
            name=j.name, type="prismatic" if j.type == "prismatic" else "revolute", placement="matrix",
            dh=None, origin_xyz=None, origin_rpy=None,
            axis=tuple(number_to_sympy(a) for a in j.axis),
            mass=number_to_sympy(body.mass), com=tuple(number_to_sympy(float(c)) for c in body.com),
            inertia=sp.Matrix(3, 3, [number_to_sympy(float(v)) for v in body.inertia.ravel()]),
            viscous=number_to_sympy(j.damping), coulomb=number_to_sympy(j.friction),
            armature=sp.Integer(0), origin_matrix=before * j.origin,
            lower=j.lower, upper=j.upper, effort=j.effort, velocity=j.velocity, link=j.child,
        ))
        before = sp.eye(4)
    frames = _frames(base, children, [j.name for j in moving], rigid_transform)
    digest = hashlib.sha256(data + selection.describe().encode()).hexdigest()
    if name is not None:
        problem = identifier_problem(name)
        if problem:
            reader.fail("--name", problem)
        identifier = name
    else:
        identifier = robot_name(robot_label)
        problem = identifier_problem(identifier) if identifier else "has no ASCII letter or digit"
        if problem:
            derived = "" if identifier == robot_label else f" as a C identifier is {identifier!r}, which"
            reader.fail("robot@name", f"{quoted(robot_label)}{derived} {problem}; choose a name with --name")
    return RobotSpec(
        name=identifier,
        description=f"{robot_label} from {Path(source).name}, chain {base} -> {tip}",
        source=source, digest=digest, reference=source, parameters=(), symbols={},
        gravity=(sp.Integer(0), sp.Integer(0), number_to_sympy(URDF_GRAVITY)), joints=tuple(out),
        load_options=selection.options(), selection=selection,
        frames=frames, tip_frame=tip,
    )


def _frames(base: str, children: dict, moving: list, rigid_transform) -> tuple:
    """Every link below ``base`` as a FrameSpec: on the body of the nearest moving joint
    above it (-1: the base), with the exact transforms of the fixed and locked joints
    between (a tool flange or TCP merged away for dynamics stays a frame). A walk with its
    own stack, like the chain's."""
    body_of = {name: index for index, name in enumerate(moving)}
    out, stack = [], [(base, -1, sp.eye(4))]
    while stack:
        link, body, offset = stack.pop()
        out.append(FrameSpec(link, body, offset))
        for j in reversed(children.get(link, [])):
            if j.name in body_of:
                # the joint's child frame is its moved frame (placement "matrix": B = I)
                stack.append((j.child, body_of[j.name], sp.eye(4)))
            else:
                stack.append((j.child, body, offset * rigid_transform(j)))
    return tuple(out)


def load(path: str, selection: ChainSelection = ChainSelection(), name: str | None = None) -> RobotSpec:
    data = files.read_input(path, "URDF", MAX_SPEC_FILE_MB)
    return parse(data, path, selection, name)
