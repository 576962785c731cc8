"""Spec, TOML: validate every field of a robot spec written in TOML, return a RobotSpec.

A spec describes a serial chain of revolute and prismatic joints. Each ``[[joints]]``
entry places one joint on the previous link (a standard or modified Denavit-Hartenberg
row, or an origin ``xyz``/``rpy`` plus an ``axis`` as in URDF) and describes the link
the joint moves: mass, centre of mass, inertia about the centre of mass, and the joint's
friction and rotor inertia. Any number may be written as an expression of the named
``[parameters]``. See ``gen/ctgen/robots/planar2.toml`` for a commented example and
docs/spec-formats.md for the full reference. A ``[dynamics]`` table instead of a chain
is read by :mod:`ctgen.spec.explicit`.

Every problem is reported as a :class:`ctgen.common.errors.SpecError` naming the file,
the field and what is wrong; nothing downstream runs on an invalid spec.
"""

from __future__ import annotations

import hashlib
import math
import re
import sys
import tomllib

import numpy as np
import sympy as sp

from ctgen.common.errors import SpecError
from ctgen.common.geometry import homogeneous, rotation_rpy, translation
from ctgen.common.text import (
    DESCRIPTION_MAX,
    frame_name_problem,
    identifier_problem,
    quoted,
    shown,
    text_problem,
)
from ctgen.spec import (
    explicit,  # noqa: F401 (parse_joints, parse_dynamics)
    payload,
)
from ctgen.spec.expressions import magnitude_problem, number_to_sympy, parse_expression
from ctgen.spec.types import (
    JOINT_TYPES,
    FrameSpec,
    JointSpec,
    RobotSpec,
    inertia_problem,
    parameter_name_problem,
)

PLACEMENTS = ("dh", "mdh", "origin")
DH_KEYS = ("a", "alpha", "d", "theta")

_TOP_KEYS = {"name", "description", "gravity", "parameters", "joints", "dynamics", "payload", "tool"}
_PAYLOAD_KEYS = {"mass", "com", "inertia", "link"}
_JOINT_KEYS = {
    "name", "type", "dh", "mdh", "origin", "axis",
    "mass", "com", "inertia", "viscous", "coulomb", "armature",
}
_ORIGIN_KEYS = {"xyz", "rpy"}
_TOOL_KEYS = {"name", "xyz", "rpy"}
#: The frame name of a ``[tool]`` table without a ``name``.
DEFAULT_TOOL = "tool"
_INERTIA_KEYS = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")


def parse(data: bytes, source: str, name: str | None = None, reference: str | None = None,
          payload_override: payload.Payload | None = None, payload_options: tuple = ()) -> RobotSpec:
    """Validate the bytes of a TOML spec.

    Parameters
    ----------
    data : bytes
        The file's contents.
    source : str
        Where they came from, for messages (``planar2 (built-in)`` or a path).
    name : str, optional
        Overrides the spec's ``name`` (the C prefix).
    reference : str, optional
        What names the spec on the command line (default ``source``).
    payload_override : Payload, optional
        Replaces the spec's ``[payload]`` (``--payload``); ``payload_options`` are the
        command-line options that give it.
    """
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise SpecError(source, "", "not UTF-8 text") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(source, "", f"malformed TOML: {exc}") from None
    except RecursionError:  # tomllib recurses once per level of nested arrays and inline tables
        field, depth = _deepest_nesting(text)
        raise SpecError(source, field, f"arrays or inline tables nested {depth} deep, too deep to read "
                                       "(a spec nests at most 3: a matrix in a table)") from None
    except ValueError as exc:  # int() refuses a literal of more than sys.get_int_max_str_digits()
        if "digits" not in str(exc):
            raise SpecError(source, "", f"malformed TOML: {quoted(str(exc), 60)}") from None
        raise SpecError(source, _long_integer_field(text), "malformed TOML: an integer literal of more than "
                        f"{sys.get_int_max_str_digits()} digits (far beyond double precision)") from None
    validator = _Validator(source, doc)
    robot = validator.robot(hashlib.sha256(data).hexdigest(), name, reference or source)
    if payload_override is not None:
        return payload.attach(robot, payload_override, source, "--payload", payload_options)
    if "payload" in doc:
        return payload.attach(robot, validator.payload(doc["payload"]), source, "payload")
    return robot


class _Validator:
    """Walks one parsed TOML document, turning fields into sympy and checking them."""

    def __init__(self, source: str, doc: dict):
        self.source = source
        self.doc = doc
        self.symbols: dict[str, sp.Symbol] = {}
        self.values: dict[sp.Symbol, float] = {}

    def fail(self, field: str, problem: str):
        raise SpecError(self.source, field, problem)

    def check_keys(self, table: dict, allowed: set, field: str):
        for key in table:
            if key not in allowed:
                where = f"{field}.{shown(key)}" if field else shown(key)
                self.fail(where, f"unknown key (allowed: {', '.join(sorted(allowed))})")

    def table(self, value, field: str) -> dict:
        if not isinstance(value, dict):
            self.fail(field, f"must be a table, got {type(value).__name__}")
        return value

    # -- numbers --------------------------------------------------------------------

    def expression(self, value, field: str) -> sp.Expr:
        """A number or an expression string, checked finite and in range (see
        ctgen.spec.expressions.magnitude_problem) at the nominal parameters."""
        if isinstance(value, bool):
            self.fail(field, "must be a number or an expression string, got a boolean")
        if isinstance(value, (int, float)):
            problem = magnitude_problem(value)
            if problem:
                self.fail(field, problem)
            expr = number_to_sympy(value)
        elif isinstance(value, str):
            expr = parse_expression(value, self.symbols, self.source, field, self.values)
        else:
            self.fail(field, f"must be a number or an expression string, got {type(value).__name__}")
        self.nominal(expr, field)
        return expr

    def nominal(self, expr: sp.Expr, field: str) -> float:
        """The value of ``expr`` at the nominal parameters; it must be a finite real within
        the range of ctgen.spec.expressions.magnitude_problem."""
        try:
            value = complex(expr.subs(self.values))
        except (TypeError, ValueError, OverflowError):
            self.fail(field, f"does not evaluate to a number: {_printed(expr)}")
        if value.imag != 0 or not math.isfinite(value.real):
            self.fail(field, f"is not a finite real number at the nominal parameters: {_printed(expr)}")
        problem = magnitude_problem(value.real)
        if problem:
            self.fail(field, problem if expr.is_Number else f"{problem} at the nominal parameters")
        return value.real

    def vector(self, value, field: str, length: int = 3) -> tuple:
        if not isinstance(value, list) or len(value) != length:
            self.fail(field, f"must be a list of {length} numbers")
        return tuple(self.expression(v, f"{field}[{i}]") for i, v in enumerate(value))

    # -- sections -------------------------------------------------------------------

    def robot(self, digest: str, name_override: str | None, reference: str) -> RobotSpec:
        self.check_keys(self.doc, _TOP_KEYS, "")
        name = name_override if name_override is not None else self.doc.get("name")
        if name is None:
            self.fail("name", "missing (the robot's name, a lower-case C identifier)")
        problem = identifier_problem(name)
        if problem:
            self.fail("--name" if name_override is not None else "name", problem)
        description = self.doc.get("description", "")
        problem = text_problem(description, DESCRIPTION_MAX)
        if problem:
            self.fail("description", problem)
        parameters = self.parameters(self.doc.get("parameters", {}))
        if "dynamics" in self.doc:
            if "tool" in self.doc:
                self.fail("tool", "not used with [dynamics]: an explicit model has no chain to attach a tool to")
            return self.explicit_robot(name, description, digest, reference, parameters)
        if "gravity" not in self.doc:
            self.fail("gravity", "missing (gravitational acceleration in the base frame, m/s^2)")
        gravity = self.vector(self.doc["gravity"], "gravity")
        joints_doc = self.doc.get("joints")
        if not isinstance(joints_doc, list) or not joints_doc:
            self.fail("joints", "missing: give at least one [[joints]] entry")
        joints = tuple(self.joint(j, i) for i, j in enumerate(joints_doc))
        names = [j.name for j in joints]
        for i, joint_name in enumerate(names):
            if names.index(joint_name) != i:
                self.fail(f"joints[{i}].name", f"duplicate joint name {quoted(joint_name)}")
        placements = {j.placement for j in joints}
        if len(placements) > 1:
            self.fail("joints", f"all joints must use one placement, got {sorted(placements)}")
        frames = tuple(FrameSpec(j.name, i, sp.eye(4)) for i, j in enumerate(joints))
        tip = joints[-1].name
        if "tool" in self.doc:
            tool = self.tool(self.doc["tool"], len(joints) - 1, names)
            frames, tip = frames + (tool,), tool.name
        return RobotSpec(
            name=name,
            description=description,
            source=self.source,
            digest=digest,
            reference=reference,
            parameters=parameters,
            symbols=dict(self.symbols),
            gravity=gravity,
            joints=joints,
            frames=frames,
            tip_frame=tip,
        )

    def tool(self, table, body: int, joint_names: list) -> FrameSpec:
        """The ``[tool]`` table: a frame ``name`` (default DEFAULT_TOOL, part of a C name: it
        names ``<r>_fk_<name>``, see frame_name_problem) at ``xyz`` (m), ``rpy`` (rad, URDF's roll-pitch-yaw) in the
        last link's frame."""
        table = self.table(table, "tool")
        self.check_keys(table, _TOOL_KEYS, "tool")
        name = table.get("name", DEFAULT_TOOL)
        if not isinstance(name, str):
            self.fail("tool.name", f"must be a string, got {type(name).__name__}")
        problem = frame_name_problem(name)
        if problem:
            self.fail("tool.name", problem)
        if name in joint_names:
            self.fail("tool.name", f"{quoted(name)} already names a joint's frame; name the tool otherwise")
        xyz = self.vector(table.get("xyz", [0, 0, 0]), "tool.xyz")
        rpy = self.vector(table.get("rpy", [0, 0, 0]), "tool.rpy")
        return FrameSpec(name, body, translation(*xyz) * homogeneous(rotation_rpy(*rpy)))

    def explicit_robot(self, name: str, description: str, digest: str, reference: str,
                       parameters: tuple) -> RobotSpec:
        """A spec with a ``[dynamics]`` table (ctgen.spec.explicit): no chain, no gravity field."""
        if "gravity" in self.doc:
            self.fail("gravity", "not used with [dynamics]: write gravity into the model's n or V")
        joints, ranges = explicit.parse_joints(self, self.doc.get("joints"))
        model = explicit.parse_dynamics(self, self.doc["dynamics"], len(joints), ranges)
        zero = sp.Integer(0)
        return RobotSpec(name=name, description=description, source=self.source, digest=digest,
                         reference=reference, parameters=parameters, symbols=dict(self.symbols), gravity=(zero, zero, zero),
                         joints=joints, explicit=model)

    def parameters(self, table) -> tuple:
        table = self.table(table, "parameters")
        out = []
        for key, value in table.items():
            field = f"parameters.{shown(key)}"
            problem = parameter_name_problem(key)
            if problem:
                self.fail(field, problem)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                self.fail(field, f"must be a number, got {type(value).__name__}")
            problem = magnitude_problem(value)
            if problem:
                self.fail(field, problem)
            symbol = sp.Symbol(key, real=True)
            self.symbols[key] = symbol
            self.values[symbol] = float(value)
            out.append((key, float(value)))
        return tuple(out)

    def joint_header(self, doc, index: int, allowed: set, default_type: str | None = None) -> tuple:
        """(field, table, name, type) of ``[[joints]]`` entry ``index``, checked; shared by
        chain specs and explicit-dynamics specs (ctgen.spec.explicit)."""
        field = f"joints[{index}]"
        doc = self.table(doc, field)
        self.check_keys(doc, allowed, field)
        name = doc.get("name", f"q{index + 1}")
        if not isinstance(name, str) or not name:
            self.fail(f"{field}.name", "must be a non-empty string")
        problem = text_problem(name)
        if problem:
            self.fail(f"{field}.name", problem)
        kind = doc.get("type", default_type)
        if kind not in JOINT_TYPES:
            shown_kind = quoted(kind) if isinstance(kind, str) else quoted(repr(kind))
            self.fail(f"{field}.type", f"must be one of {', '.join(JOINT_TYPES)}, got {shown_kind}")
        return field, doc, name, kind

    def joint(self, doc, index: int) -> JointSpec:
        field, doc, name, kind = self.joint_header(doc, index, _JOINT_KEYS)

        given = [p for p in PLACEMENTS if p in doc]
        if len(given) != 1:
            self.fail(field, "give exactly one placement: dh, mdh, or origin (with axis)")
        placement = given[0]
        dh = origin_xyz = origin_rpy = None
        if placement in ("dh", "mdh"):
            if "axis" in doc:
                self.fail(f"{field}.axis", f"not allowed with {placement}: the axis is z")
            table = self.table(doc[placement], f"{field}.{placement}")
            self.check_keys(table, set(DH_KEYS), f"{field}.{placement}")
            for key in DH_KEYS:
                if key not in table:
                    self.fail(f"{field}.{placement}.{key}", "missing")
            dh = {k: self.expression(table[k], f"{field}.{placement}.{k}") for k in DH_KEYS}
            axis = (sp.Integer(0), sp.Integer(0), sp.Integer(1))
        else:
            table = self.table(doc["origin"], f"{field}.origin")
            self.check_keys(table, _ORIGIN_KEYS, f"{field}.origin")
            origin_xyz = self.vector(table.get("xyz", [0, 0, 0]), f"{field}.origin.xyz")
            origin_rpy = self.vector(table.get("rpy", [0, 0, 0]), f"{field}.origin.rpy")
            if "axis" not in doc:
                self.fail(f"{field}.axis", "missing (required with origin)")
            axis = self.vector(doc["axis"], f"{field}.axis")
            length = math.sqrt(sum(self.nominal(a, f"{field}.axis") ** 2 for a in axis))
            if length < 1e-12:
                self.fail(f"{field}.axis", "has zero length")

        if "mass" not in doc:
            self.fail(f"{field}.mass", "missing (link mass in kg; 0 for a massless link)")
        mass = self.expression(doc["mass"], f"{field}.mass")
        if self.nominal(mass, f"{field}.mass") < 0:
            self.fail(f"{field}.mass", f"must be >= 0, got {self.nominal(mass, field)}")
        com = self.vector(doc.get("com", [0, 0, 0]), f"{field}.com")
        inertia = self.inertia(doc.get("inertia"), f"{field}.inertia")

        scalars = {}
        for key in ("viscous", "coulomb", "armature"):
            scalars[key] = self.expression(doc.get(key, 0), f"{field}.{key}")
            if self.nominal(scalars[key], f"{field}.{key}") < 0:
                self.fail(f"{field}.{key}", "must be >= 0")
        return JointSpec(
            name=name, type=kind, placement=placement, dh=dh,
            origin_xyz=origin_xyz, origin_rpy=origin_rpy, axis=axis,
            mass=mass, com=com, inertia=inertia, **scalars,
        )

    def payload(self, doc) -> payload.Payload:
        """The ``[payload]`` table: mass (required), com, inertia (as a link's), link (a
        joint's name); numbers may be expressions, taken at the nominal parameters."""
        doc = self.table(doc, "payload")
        self.check_keys(doc, _PAYLOAD_KEYS, "payload")
        if "mass" not in doc:
            self.fail("payload.mass", "missing (the payload's mass in kg)")
        mass = self.nominal(self.expression(doc["mass"], "payload.mass"), "payload.mass")
        com = [self.nominal(c, f"payload.com[{i}]")
               for i, c in enumerate(self.vector(doc.get("com", [0, 0, 0]), "payload.com"))]
        matrix = self.inertia(doc.get("inertia"), "payload.inertia")
        numbers = np.array([[self.nominal(v, "payload.inertia") for v in row] for row in matrix.tolist()])
        link = doc.get("link")
        if link is not None and (not isinstance(link, str) or not link):
            self.fail("payload.link", "must be the name of a joint (the body that joint moves)")
        inertia = (numbers[0, 0], numbers[1, 1], numbers[2, 2], numbers[0, 1], numbers[0, 2], numbers[1, 2])
        return payload.Payload(mass, tuple(com), tuple(float(v) for v in inertia), link)

    def inertia(self, value, field: str) -> sp.Matrix:
        """A 3x3 list or an ``{ixx, iyy, izz, ixy, ixz, iyz}`` table; zero if absent."""
        if value is None:
            return sp.zeros(3, 3)
        if isinstance(value, dict):
            self.check_keys(value, set(_INERTIA_KEYS), field)
            e = {k: self.expression(value.get(k, 0), f"{field}.{k}") for k in _INERTIA_KEYS}
            matrix = sp.Matrix([
                [e["ixx"], e["ixy"], e["ixz"]],
                [e["ixy"], e["iyy"], e["iyz"]],
                [e["ixz"], e["iyz"], e["izz"]],
            ])
        elif isinstance(value, list) and len(value) == 3 and all(
            isinstance(row, list) and len(row) == 3 for row in value
        ):
            matrix = sp.Matrix(
                [[self.expression(v, f"{field}[{i}][{j}]") for j, v in enumerate(row)]
                 for i, row in enumerate(value)]
            )
        else:
            self.fail(field, "must be a 3x3 list of lists or a table {ixx, iyy, izz, ixy, ixz, iyz}")
        numeric = np.array([[self.nominal(v, field) for v in row] for row in matrix.tolist()])
        problem = inertia_problem(numeric)
        if problem:
            self.fail(field, problem)
        return matrix


def _printed(expr: sp.Expr) -> str:
    """An expression for a one-line message: quoted, cut short, never the whole of a huge one."""
    try:
        return quoted(str(expr))
    except ValueError:  # an integer of more digits than Python prints
        return "(an expression too large to print)"


def _field_at(text: str, offset: int) -> str:
    """Roughly the dotted field of the value at ``offset`` of TOML ``text``, for a message
    about a file tomllib could not read: the last ``[table]`` or ``[[array]]`` header before
    it (an array with its index) and the last ``key =`` line."""
    before = text[:offset]
    table, index = "", None
    for header in re.finditer(r"^[ \t]*(\[\[?)[ \t]*([^\]\n]+?)[ \t]*\]", before, re.MULTILINE):
        name = header.group(2)
        if header.group(1) == "[[":
            index = 0 if name != table or index is None else index + 1
        else:
            index = None
        table = name
    keys = re.findall(r"^[ \t]*([A-Za-z0-9_\-.\"' ]+?)[ \t]*=", before, re.MULTILINE)
    key = keys[-1].strip() if keys else ""
    prefix = shown(table) if index is None else f"{shown(table)}[{index}]"
    return ".".join(part for part in (prefix if table else "", shown(key) if key else "") if part)


def _deepest_nesting(text: str) -> tuple[str, int]:
    """(field, depth) of the most deeply nested array or inline table of TOML ``text``:
    brackets counted outside strings and comments."""
    depth = deepest = 0
    at = 0
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        if ch == "#":
            i = text.find("\n", i)
            i = n if i < 0 else i
            continue
        if ch in "\"'":
            quote = ch * 3 if text.startswith(ch * 3, i) else ch
            j = i + len(quote)
            while j < n and not text.startswith(quote, j) and not (len(quote) == 1 and text[j] == "\n"):
                j += 2 if ch == '"' and text[j] == "\\" else 1
            i = j + len(quote)
            continue
        if ch in "[{":
            depth += 1
            if depth > deepest:
                deepest, at = depth, i
        elif ch in "]}":
            depth = max(depth - 1, 0)
        i += 1
    return _field_at(text, at), deepest


def _long_integer_field(text: str) -> str:
    """The field of the first integer literal of TOML ``text`` too long for int()."""
    match = re.search(r"[0-9_]{1000,}", text)
    return _field_at(text, match.start()) if match else ""
