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

#: Tolerance on inertia checks (kg m^2), relative to the largest principal moment: the
#: triangle inequality holds with equality for thin rods and planar bodies, so printed
#: values may violate it by rounding.
INERTIA_RELATIVE_TOLERANCE = 1e-9

JOINT_TYPES = ("revolute", "prismatic")
#: A robot name: the prefix of every emitted C symbol (see :func:`identifier_problem`).
ROBOT_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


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

    @property
    def nq(self) -> int:
        return len(self.joints)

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
        """The command-line options that make this selection."""
        out = [f"--base {shlex.quote(self.base)}"] if self.base else []
        out += [f"--tip {shlex.quote(self.tip)}"] if self.tip else []
        out += [f"--lock {shlex.quote(f'{k}={v!r}')}" for k, v in sorted(self.locks.items())]
        return tuple(out) + (() if self.friction else ("--no-friction",))

    def describe(self) -> str:
        locks = ",".join(f"{k}={v!r}" for k, v in sorted(self.locks.items()))
        return f"base={self.base} tip={self.tip} locks={locks} friction={self.friction}"


def joint_symbols(n: int) -> tuple[sp.Matrix, sp.Matrix]:
    """Real symbols q1..qn and dq1..dqn, the joint variables of every derivation."""
    q = sp.Matrix(sp.symbols(f"q1:{n + 1}", real=True))
    dq = sp.Matrix(sp.symbols(f"dq1:{n + 1}", real=True))
    return q, dq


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
