"""Stage 1, spec: load a robot spec (TOML), validate every field, return a RobotSpec.

A spec describes a serial chain of revolute and prismatic joints. Each ``[[joints]]``
entry places one joint on the previous link (a standard or modified Denavit-Hartenberg
row, or an origin ``xyz``/``rpy`` plus an ``axis`` as in URDF) and describes the link
the joint moves: mass, centre of mass, inertia about the centre of mass, and the joint's
friction and rotor inertia. Any number may be written as an expression of the named
``[parameters]``. See ``gen/robots/planar2.toml`` for a commented example and the README
for the full reference.

Every problem is reported as a :class:`gen.errors.SpecError` naming the file, the field
and what is wrong; nothing downstream runs on an invalid spec.
"""

from __future__ import annotations

import hashlib
import math
import re
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import sympy as sp

from gen.errors import SpecError
from gen.expressions import number_to_sympy, parse_expression

#: Tolerance on inertia checks (kg m^2), relative to the largest principal moment: the
#: triangle inequality holds with equality for thin rods and planar bodies, so printed
#: values may violate it by rounding.
INERTIA_RELATIVE_TOLERANCE = 1e-9

JOINT_TYPES = ("revolute", "prismatic")
PLACEMENTS = ("dh", "mdh", "origin")
DH_KEYS = ("a", "alpha", "d", "theta")

_TOP_KEYS = {"name", "description", "gravity", "parameters", "joints", "dynamics"}
_JOINT_KEYS = {
    "name", "type", "dh", "mdh", "origin", "axis",
    "mass", "com", "inertia", "viscous", "coulomb", "armature",
}
_ORIGIN_KEYS = {"xyz", "rpy"}
_INERTIA_KEYS = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
_IDENTIFIER = re.compile(r"^[a-z][a-z0-9_]*$")


@dataclass(frozen=True)
class JointSpec:
    """One joint and the link it moves; every number is a sympy expression of parameters.

    Attributes
    ----------
    name : str
    type : {"revolute", "prismatic"}
    placement : {"dh", "mdh", "origin", "matrix"}
        How the joint sits on the previous link's frame.
    dh : dict of str to sympy.Expr or None
        ``a`` (m), ``alpha`` (rad), ``d`` (m), ``theta`` (rad) for ``dh``/``mdh``; ``theta``
        (revolute) or ``d`` (prismatic) is the offset added to the joint variable.
    origin_xyz, origin_rpy : tuple of 3 sympy.Expr or None
        Joint frame in the previous link frame (m; roll-pitch-yaw in rad, URDF order).
    axis : tuple of 3 sympy.Expr
        Joint axis in the joint frame; (0, 0, 1) for DH placements. Not normalised.
    mass : sympy.Expr
        Link mass (kg).
    com : tuple of 3 sympy.Expr
        Centre of mass in the link frame (m).
    inertia : sympy.Matrix, shape (3, 3)
        Inertia about the centre of mass, link frame axes (kg m^2).
    viscous, coulomb : sympy.Expr
        Joint friction tau_f = viscous * dq + coulomb * sign(dq) (N m s/rad, N m).
    armature : sympy.Expr
        Rotor inertia reflected through the gear, added to M's diagonal (kg m^2).
    origin_matrix : sympy.Matrix, shape (4, 4), or None
        Joint frame in the previous link frame as one transform (placement ``matrix``:
        URDF input, where fixed joints merged into a link compose into one transform).
    lower, upper, effort, velocity : float or None
        Position limits (rad or m), effort limit (N m or N) and velocity limit, if known.
    """

    name: str
    type: str
    placement: str
    dh: dict | None
    origin_xyz: tuple | None
    origin_rpy: tuple | None
    axis: tuple
    mass: sp.Expr
    com: tuple
    inertia: sp.Matrix
    viscous: sp.Expr
    coulomb: sp.Expr
    armature: sp.Expr
    origin_matrix: sp.Matrix | None = None
    lower: float | None = None
    upper: float | None = None
    effort: float | None = None
    velocity: float | None = None


@dataclass(frozen=True)
class RobotSpec:
    """A validated robot spec.

    Attributes
    ----------
    name : str
        Lower-case C identifier, the prefix of every generated symbol.
    description : str
    source : str
        Where it came from: a built-in name or the file's name (for messages and banners).
    digest : str
        SHA-256 of the spec file's bytes, recorded in generated banners.
    parameters : tuple of (str, float)
        Named parameters with their nominal values, in file order.
    symbols : dict of str to sympy.Symbol
        One real symbol per parameter.
    gravity : tuple of 3 sympy.Expr
        Gravitational acceleration in the base frame (m/s^2).
    joints : tuple of JointSpec
        Base to tip.
    load_options : tuple of str
        Command-line options that reproduce this load (a URDF's --base, --tip, --lock).
    explicit : gen.explicit.ExplicitDynamics or None
        The dynamics given directly (a ``[dynamics]`` table) instead of derived from a
        chain; then ``joints`` carry only names and types and ``gravity`` is zero.
    """

    name: str
    description: str
    source: str
    digest: str
    parameters: tuple
    symbols: dict
    gravity: tuple
    joints: tuple
    load_options: tuple = ()
    explicit: object = None

    @property
    def nq(self) -> int:
        return len(self.joints)

    @property
    def parameter_values(self) -> dict:
        """``{symbol: nominal value}``, for substituting the numbers in."""
        return {self.symbols[k]: v for k, v in self.parameters}


def builtin_robots() -> list[str]:
    """Names of the specs shipped in ``gen/robots/``."""
    folder = resources.files("gen.robots")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def resolve(reference: str) -> tuple[str, bytes]:
    """Find a spec by built-in name or path; return (display source, file bytes).

    Raises
    ------
    SpecError
        If nothing can be read there, or the file is a URDF (not supported yet).
    """
    path = Path(reference)
    if path.suffix.lower() == ".toml" or path.exists():
        try:
            return reference, path.read_bytes()
        except OSError as exc:
            raise SpecError(reference, "", f"cannot read spec: {exc.strerror}") from None
    if reference in builtin_robots():
        data = (resources.files("gen.robots") / f"{reference}.toml").read_bytes()
        return f"{reference} (built-in)", data
    known = ", ".join(builtin_robots())
    raise SpecError(reference, "", f"no such spec file or built-in robot (built-in: {known})")


def load(reference: str, name: str | None = None, selection=None) -> RobotSpec:
    """Load and validate a spec.

    Parameters
    ----------
    reference : str
        A built-in robot name (``planar2``), a path to a ``.toml`` spec or to a ``.urdf``.
    name : str, optional
        Overrides the spec's ``name`` (the C prefix).
    selection : gen.urdf.ChainSelection, optional
        For a URDF: base and tip links, locked joints, friction on or off.
    """
    if Path(reference).suffix.lower() == ".urdf":
        from gen import urdf

        return urdf.load(reference, selection or urdf.ChainSelection(), name)
    if selection is not None and selection != type(selection)():
        raise SpecError(reference, "", "--base, --tip and --lock apply to URDF input only")
    source, data = resolve(reference)
    return parse(data, source, name)


def parse(data: bytes, source: str, name: str | None = None) -> RobotSpec:
    """Validate the bytes of a TOML spec; see :func:`load`."""
    try:
        doc = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError:
        raise SpecError(source, "", "not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(source, "", f"malformed TOML: {exc}") from None
    return _Validator(source, doc).robot(hashlib.sha256(data).hexdigest(), name)


def inertia_problem(inertia: np.ndarray) -> str | None:
    """Why a 3x3 inertia about the centre of mass is not physical, or None if it is.

    It must be symmetric and positive semi-definite, and its principal moments must
    satisfy the triangle inequality (each at most the sum of the other two), which every
    real mass distribution does.
    """
    scale = max(np.abs(inertia).max(), 1e-300)
    tolerance = INERTIA_RELATIVE_TOLERANCE * scale
    if np.abs(inertia - inertia.T).max() > tolerance:
        return "is not symmetric"
    moments = np.linalg.eigvalsh(inertia)
    if moments[0] < -tolerance:
        return f"is not positive semi-definite (principal moments {moments.tolist()})"
    if moments[0] + moments[1] < moments[2] - tolerance:
        return f"violates the triangle inequality of principal moments {moments.tolist()}"
    return None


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
                where = f"{field}.{key}" if field else key
                self.fail(where, f"unknown key (allowed: {', '.join(sorted(allowed))})")

    def table(self, value, field: str) -> dict:
        if not isinstance(value, dict):
            self.fail(field, f"must be a table, got {type(value).__name__}")
        return value

    # -- numbers --------------------------------------------------------------------

    def expression(self, value, field: str) -> sp.Expr:
        """A number or an expression string, checked finite at the nominal parameters."""
        if isinstance(value, bool):
            self.fail(field, "must be a number or an expression string, got a boolean")
        if isinstance(value, (int, float)):
            if not math.isfinite(value):
                self.fail(field, f"must be a finite number, got {value}")
            expr = number_to_sympy(value)
        elif isinstance(value, str):
            expr = parse_expression(value, self.symbols, self.source, field)
        else:
            self.fail(field, f"must be a number or an expression string, got {type(value).__name__}")
        self.nominal(expr, field)
        return expr

    def nominal(self, expr: sp.Expr, field: str) -> float:
        """The value of ``expr`` at the nominal parameters; it must be a finite real."""
        try:
            value = complex(expr.subs(self.values))
        except (TypeError, ValueError):
            self.fail(field, f"does not evaluate to a number: {expr}")
        if value.imag != 0 or not math.isfinite(value.real):
            self.fail(field, f"is not a finite real number at the nominal parameters: {expr}")
        return value.real

    def vector(self, value, field: str, length: int = 3) -> tuple:
        if not isinstance(value, list) or len(value) != length:
            self.fail(field, f"must be a list of {length} numbers")
        return tuple(self.expression(v, f"{field}[{i}]") for i, v in enumerate(value))

    # -- sections -------------------------------------------------------------------

    def robot(self, digest: str, name_override: str | None) -> RobotSpec:
        self.check_keys(self.doc, _TOP_KEYS, "")
        name = name_override if name_override is not None else self.doc.get("name")
        if name is None:
            self.fail("name", "missing (the robot's name, a lower-case C identifier)")
        if not isinstance(name, str) or not _IDENTIFIER.match(name):
            self.fail("name", f"must be a lower-case C identifier like 'planar2', got {name!r}")
        description = self.doc.get("description", "")
        if not isinstance(description, str):
            self.fail("description", "must be a string")
        parameters = self.parameters(self.doc.get("parameters", {}))
        if "dynamics" in self.doc:
            return self.explicit_robot(name, description, digest, parameters)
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
                self.fail(f"joints[{i}].name", f"duplicate joint name {joint_name!r}")
        placements = {j.placement for j in joints}
        if len(placements) > 1:
            self.fail("joints", f"all joints must use one placement, got {sorted(placements)}")
        return RobotSpec(
            name=name,
            description=description,
            source=self.source,
            digest=digest,
            parameters=parameters,
            symbols=dict(self.symbols),
            gravity=gravity,
            joints=joints,
        )

    def explicit_robot(self, name: str, description: str, digest: str, parameters: tuple) -> RobotSpec:
        """A spec with a ``[dynamics]`` table (gen/explicit.py): no chain, no gravity field."""
        from gen import explicit

        if "gravity" in self.doc:
            self.fail("gravity", "not used with [dynamics]: write gravity into the model's n or V")
        joints, ranges = explicit.parse_joints(self, self.doc.get("joints"))
        model = explicit.parse_dynamics(self, self.doc["dynamics"], len(joints), ranges)
        zero = sp.Integer(0)
        return RobotSpec(name=name, description=description, source=self.source, digest=digest,
                         parameters=parameters, symbols=dict(self.symbols), gravity=(zero, zero, zero),
                         joints=joints, explicit=model)

    def parameters(self, table) -> tuple:
        table = self.table(table, "parameters")
        out = []
        for key, value in table.items():
            field = f"parameters.{key}"
            if not re.match(r"^[A-Za-z][A-Za-z0-9_]*$", key) or key in ("pi",):
                self.fail(field, "parameter names must be identifiers that start with a letter, other than 'pi'")
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                self.fail(field, f"must be a number, got {type(value).__name__}")
            if not math.isfinite(value):
                self.fail(field, f"must be a finite number, got {value}")
            symbol = sp.Symbol(key, real=True)
            self.symbols[key] = symbol
            self.values[symbol] = float(value)
            out.append((key, float(value)))
        return tuple(out)

    def joint_header(self, doc, index: int, allowed: set, default_type: str | None = None) -> tuple:
        """(field, table, name, type) of ``[[joints]]`` entry ``index``, checked; shared by
        chain specs and explicit-dynamics specs (gen/explicit.py)."""
        field = f"joints[{index}]"
        doc = self.table(doc, field)
        self.check_keys(doc, allowed, field)
        name = doc.get("name", f"q{index + 1}")
        if not isinstance(name, str) or not name:
            self.fail(f"{field}.name", "must be a non-empty string")
        kind = doc.get("type", default_type)
        if kind not in JOINT_TYPES:
            self.fail(f"{field}.type", f"must be one of {', '.join(JOINT_TYPES)}, got {kind!r}")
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
