"""Spec, types: the validated description of an arm that every later stage reads.

A :class:`RobotSpec` is what ``ctgen.spec.load`` returns for a TOML spec, a URDF chain or
an explicit-dynamics spec; numbers are exact sympy expressions of the named parameters.
"""

from __future__ import annotations

import re
import shlex
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from ctgen.common.text import C_KEYWORDS, NAME_MAX, quoted

#: Tolerance on inertia checks (kg m^2), relative to the largest principal moment: the
#: triangle inequality holds with equality for thin rods and planar bodies, so printed
#: values may violate it by rounding.
INERTIA_RELATIVE_TOLERANCE = 1e-9

#: Largest spec file read, TOML or URDF (MB): a URDF of the 500 links allowed, with
#: visual and collision elements, is a few MB; this leaves room for comments.
MAX_SPEC_FILE_MB = 100.0
JOINT_TYPES = ("revolute", "prismatic")
#: A parameter name: an identifier that starts with a letter (a sympy symbol, a header entry).
PARAMETER_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
#: The joint variables of every derivation (:func:`joint_symbols`) and their companions,
#: for every index: a parameter called ``q2`` would be the same sympy symbol as the second
#: joint angle, and the link length would silently become the angle.
JOINT_VARIABLE = re.compile(r"(?:q|dq|ddq|tau)[0-9]+")
#: The names the generated functions give their inputs (ctgen.codegen.laws, functions,
#: linearise; the spec stage cannot import them): a parameter must not be mistaken for one.
PORT_NAMES = frozenset({"q", "dq", "qr", "dqr", "ddqr", "kp", "kv", "ki", "z", "u", "qdd", "ddq", "tau",
                        "p", "pc", "mc_scale", "nc_scale", "pr", "Rr", "dxr", "ddxr", "kp_null", "kv_null",
                        "damping"})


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
    link : str or None
        The name of the body it moves where the input names bodies (a URDF's child link).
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
    link: str | None = None


@dataclass(frozen=True)
class FrameSpec:
    """A frame rigidly attached to a link of the chain (or to the base), for kinematics.

    Attributes
    ----------
    name : str
        A joint's name (TOML: the frame of the link that joint moves), a URDF link's
        name, or the ``[tool]`` frame's name. Text checked by
        :func:`ctgen.common.text.text_problem`; it becomes part of a C name only after
        :func:`ctgen.common.text.identifier_problem` (``--frame``).
    body : int
        Index of the joint whose link carries it (0-based), or -1 for the base.
    offset : sympy.Matrix, shape (4, 4)
        The frame in that link's frame (the frame after the joint's B transform), m and rad.
    """

    name: str
    body: int
    offset: sp.Matrix


@dataclass(frozen=True)
class RobotSpec:
    """A validated robot spec.

    Attributes
    ----------
    name : str
        Lower-case C identifier, the prefix of every generated symbol (validated by
        :func:`ctgen.common.text.identifier_problem`).
    description : str
        Free text (no control or format characters, see
        :func:`ctgen.common.text.text_problem`); emitted only through c_comment.
    source : str
        Where it came from, for messages: ``planar2 (built-in)`` or the path as given.
    reference : str
        What names it on the command line: the built-in name or the path as given; the
        banner's regenerate command uses its file name.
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
    explicit : ctgen.spec.explicit.ExplicitDynamics or None
        The dynamics given directly (a ``[dynamics]`` table) instead of derived from a
        chain; then ``joints`` carry only names and types and ``gravity`` is zero.
    payload : ctgen.spec.payload.Payload or None
        The payload merged into a body (its ``link`` the joint's name), whose numbers are the
        parameters ``payload_mass``, ``payload_cx``, ... (see ctgen.spec.payload).
    selection : ChainSelection or None
        For a URDF, the chain selection it was read with (which joints move, which are
        locked at what value, friction on or off), so that a second reader of the same
        file (MuJoCo, ctgen.simulate.mujoco_plant) can be given the same arm; None otherwise.
    frames : tuple of FrameSpec
        Every frame kinematics can be generated for (none for explicit dynamics).
    tip_frame : str or None
        The name of the frame ``<r>_fk``, ``<r>_J`` and the task-space laws are about:
        the ``[tool]`` frame, else the last joint's link (TOML); the ``--tip`` link (URDF).
    """

    name: str
    description: str
    source: str
    digest: str
    reference: str
    parameters: tuple
    symbols: dict
    gravity: tuple
    joints: tuple
    load_options: tuple = ()
    explicit: object = None
    payload: object = None
    selection: ChainSelection | None = None
    frames: tuple = ()
    tip_frame: str | None = None

    @property
    def nq(self) -> int:
        return len(self.joints)

    def frame(self, name: str) -> FrameSpec:
        """The frame called ``name``; KeyError if there is none."""
        for frame in self.frames:
            if frame.name == name:
                return frame
        raise KeyError(name)

    @property
    def parameter_values(self) -> dict:
        """``{symbol: nominal value}``, for substituting the numbers in."""
        return {self.symbols[k]: v for k, v in self.parameters}


@dataclass(frozen=True)
class ChainSelection:
    """Which part of a URDF tree to use (ignored by TOML specs, which are one chain).

    Attributes
    ----------
    base, tip : str or None
        Link names; the root link and the unique deepest leaf by default.
    locks : dict of str to float
        Joints held at a value (rad or m); joints off the chain not named here are at 0.
    friction : bool
        Read ``<dynamics damping friction>``; off to compare with tools that ignore them.
    """

    base: str | None = None
    tip: str | None = None
    locks: dict = field(default_factory=dict)
    friction: bool = True

    def options(self) -> tuple:
        """The command-line options that make this selection, quoted for a POSIX shell
        (a banner prints them; ctgen.codegen.emit escapes the whole command for C)."""
        out = [_option("--base", self.base)] if self.base else []
        out += [_option("--tip", self.tip)] if self.tip else []
        out += [_option("--lock", f"{k}={v!r}") for k, v in sorted(self.locks.items())]
        return tuple(out) + (() if self.friction else ("--no-friction",))

    def describe(self) -> str:
        locks = ",".join(f"{k}={v!r}" for k, v in sorted(self.locks.items()))
        return f"base={self.base} tip={self.tip} locks={locks} friction={self.friction}"


def _option(flag: str, value: str) -> str:
    """``--flag VALUE``, shell-quoted; ``--flag=VALUE`` when VALUE starts with '-', which
    argparse would otherwise take for an option."""
    return f"{flag}={shlex.quote(value)}" if value.startswith("-") else f"{flag} {shlex.quote(value)}"


def parameter_name_problem(name: str) -> str | None:
    """Why ``name`` cannot name a spec parameter, or None if it can: an identifier that
    starts with a letter, at most 128 characters, not ``pi``, not a joint variable
    (JOINT_VARIABLE), not an input of a generated function (PORT_NAMES), not a C keyword."""
    if not PARAMETER_NAME.fullmatch(name) or len(name) > NAME_MAX:
        return (f"parameter names must be identifiers that start with a letter (at most {NAME_MAX} "
                f"characters), got {quoted(name)}")
    if name == "pi":
        return "'pi' is the constant pi; name the parameter otherwise"
    if JOINT_VARIABLE.fullmatch(name):
        return (f"{name!r} is reserved: q<i>, dq<i>, ddq<i> and tau<i> are the joint variables; "
                "rename the parameter")
    if name in PORT_NAMES:
        return (f"{name!r} is reserved: it names an input of the generated functions "
                f"({', '.join(sorted(PORT_NAMES))}); rename the parameter")
    if name in C_KEYWORDS:
        return f"{name!r} is reserved: a C keyword; rename the parameter"
    return None


def joint_symbols(n: int) -> tuple[sp.Matrix, sp.Matrix]:
    """Real symbols q1..qn and dq1..dqn, the joint variables of every derivation."""
    q = sp.Matrix(sp.symbols(f"q1:{n + 1}", real=True))
    dq = sp.Matrix(sp.symbols(f"dq1:{n + 1}", real=True))
    return q, dq


def inertia_problem(inertia: np.ndarray) -> str | None:
    """Why a 3x3 inertia about the centre of mass is not physical, or None if it is.

    It must be symmetric and positive semi-definite, and its principal moments must
    satisfy the triangle inequality (each at most the sum of the other two), which every
    real mass distribution does. The spec readers bound the entries first
    (ctgen.spec.expressions.MAX_MAGNITUDE); an overflow is reported, never warned about.
    """
    try:
        with np.errstate(over="raise", invalid="raise", divide="raise"):  # underflow is harmless here
            scale = max(np.abs(inertia).max(), 1e-300)
            tolerance = INERTIA_RELATIVE_TOLERANCE * scale
            if np.abs(inertia - inertia.T).max() > tolerance:
                return "is not symmetric"
            moments = np.linalg.eigvalsh(inertia)
            if moments[0] < -tolerance:
                return f"is not positive semi-definite (principal moments {moments.tolist()})"
            if moments[0] + moments[1] < moments[2] - tolerance:
                return f"violates the triangle inequality of principal moments {moments.tolist()}"
    except (FloatingPointError, np.linalg.LinAlgError) as exc:
        return f"cannot be checked in double precision ({exc}): its entries are out of range"
    return None


def _at(expr, values: dict) -> float:
    """``expr`` (a sympy expression of parameters) at ``values`` ({symbol: number}); NaN
    where it has no finite real value (a division by zero such as a merged body of zero
    total mass)."""
    try:
        return float(sp.sympify(expr).xreplace(values))
    except (TypeError, ValueError):
        return float("nan")


def bodies_problem(spec: RobotSpec, values: dict) -> tuple[str, str] | None:
    """(field, problem) for the first body that is not physical when the parameters take
    ``values`` ({name: number}, the others nominal), or None: every mass, centre of mass,
    inertia and friction finite, masses and friction >= 0, inertias as
    :func:`inertia_problem` requires. The spec readers check this at the nominal values;
    this is the check for values given later (a plant's ``--plant-param``).
    An explicit-dynamics spec has no bodies (None)."""
    if spec.explicit is not None:
        return None
    at = {spec.symbols[k]: v for k, v in {**dict(spec.parameters), **values}.items() if k in spec.symbols}
    for i, joint in enumerate(spec.joints):
        field = f"joints[{i}] ({quoted(joint.name, 40)})"
        numbers = {"mass": _at(joint.mass, at), **{f"com[{k}]": _at(c, at) for k, c in enumerate(joint.com)},
                   "viscous": _at(joint.viscous, at), "coulomb": _at(joint.coulomb, at),
                   "armature": _at(joint.armature, at)}
        inertia = np.array([[_at(v, at) for v in row] for row in joint.inertia.tolist()])
        carries = spec.payload is not None and joint.name == spec.payload.link
        no_value = "has no finite value" + (" (its mass plus the payload's must stay > 0)" if carries else "")
        for key, value in numbers.items():
            if not np.isfinite(value):
                return f"{field}.{key}", no_value
            if value < 0 and not key.startswith("com"):
                return f"{field}.{key}", f"must be >= 0, got {value!r}"
        if not np.isfinite(inertia).all():
            return f"{field}.inertia", no_value
        problem = inertia_problem(inertia)
        if problem:
            return f"{field}.inertia", problem
    return None
