"""Spec, uncertain parameters: ``--uncertain NAME=LO:HI`` in physical terms, as runtime parameters.

Each uncertain quantity is one real number theta (in its own unit) whose plant value differs
from the controller's nominal theta_0. Every name acts *linearly* on the spec's parameter
vector p (the ``p`` of a ``--symbolic-params`` build):

    p(theta) = p_0 + D (theta - theta_0),    D of shape (len(p), number of names)

so that the analysis can set any combination of them per operating point. The names:

``<parameter>``
    A spec parameter (its own unit; ``payload_mass`` kg, ``payload_cx`` m, ...).
``payload.mass`` (kg)
    The payload's mass (the spec's payload, else a payload of nominal 0 kg on the last body).
``payload.com`` (m)
    The distance of the payload's centre of mass from its body's frame origin along the axis
    of the joint that moves the body (a tool's length on a wrist flange); the other
    components held.
``payload.inertia`` (kg m^2)
    The payload's moment of inertia about each axis through its centre, added equally to
    Ixx, Iyy and Izz (nominal: the mean of the three).
``<link>.mass`` (kg)
    A body's mass, its centre of mass and its rotational inertia about that centre held.
``<link>.inertia`` (a scale, 1 nominal)
    A factor on a body's rotational inertia about its centre of mass.
``<joint>.viscous`` (N m s/rad), ``<joint>.coulomb`` (N m)
    A joint's friction coefficients.

``<link>`` and ``<joint>`` are a joint's name or, in a URDF, the name of the link it moves.
The body and friction names turn the number in the spec into a new parameter (``body3_mass``,
``body3_inertia``, ``joint3_viscous``, ``joint3_coulomb``, 1-based), so that the plant's value
can differ from the controller's; the payload names attach a payload of nominal zero when
the spec has none.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace

import numpy as np
import sympy as sp

from ctgen.common.errors import UsageError
from ctgen.common.text import quoted
from ctgen.spec.payload import attach, body_index, zero_payload
from ctgen.spec.types import RobotSpec

#: ``--uncertain`` syntax: a name, ``=``, two numbers separated by ``:``.
_OPTION = re.compile(r"(?P<name>[^=]+)=(?P<low>[^:]+):(?P<high>.+)")
#: Units of the payload names and of the payload parameters.
PAYLOAD_UNITS = {"mass": "kg", "com": "m", "inertia": "kg m^2"}
_PARAMETER_UNITS = {"payload_mass": "kg", **{f"payload_c{a}": "m" for a in "xyz"},
                    **{f"payload_i{a}": "kg m^2" for a in ("xx", "yy", "zz", "xy", "xz", "yz")}}
#: Unit of each body or joint quantity, for a revolute joint (prismatic in brackets in the docs).
BODY_UNITS = {"mass": "kg", "inertia": "x nominal", "viscous": "N m s/rad", "coulomb": "N m"}
#: Quantities that no physical plant has below zero.
NON_NEGATIVE = ("mass", "inertia", "viscous", "coulomb")
#: Largest magnitude of a bound: far beyond any arm's parameter, and products stay finite.
MAX_BOUND = 1e9


@dataclass(frozen=True)
class UncertainRange:
    """One ``--uncertain NAME=LO:HI`` as given (not yet resolved against a spec)."""

    name: str
    low: float
    high: float


def parse_option(text: str) -> UncertainRange:
    """``NAME=LO:HI`` -> UncertainRange.

    Raises
    ------
    ValueError
        With a one-line reason.
    """
    found = _OPTION.fullmatch(text.strip())
    if found is None:
        raise ValueError(f"expected NAME=LO:HI, got {quoted(text)}")
    try:
        low, high = float(found.group("low")), float(found.group("high"))
    except ValueError:
        raise ValueError(f"LO and HI must be numbers, got {quoted(text)}") from None
    if not (math.isfinite(low) and math.isfinite(high)) or max(abs(low), abs(high)) > MAX_BOUND:
        raise ValueError(f"LO and HI must be finite and at most {MAX_BOUND:g} in magnitude, got {quoted(text)}")
    if not low < high:
        raise ValueError(f"LO must be below HI, got {quoted(text)}")
    return UncertainRange(found.group("name").strip(), low, high)


@dataclass(frozen=True)
class Uncertain:
    """One resolved uncertain quantity.

    Attributes
    ----------
    name : str
        As given (``payload.mass``, ``q3.viscous``, ``m2``).
    low, high, nominal : float
        The range and the controller's value (theta_0), in ``unit``.
    unit : str
    direction : dict of str to float
        d p / d theta: the parameters it moves and by how much per unit.
    """

    name: str
    low: float
    high: float
    nominal: float
    unit: str
    direction: dict


@dataclass(frozen=True)
class UncertainModel:
    """A spec whose parameters carry every uncertain quantity, and the map theta -> p.

    Attributes
    ----------
    spec : RobotSpec
        The spec to generate with symbolic parameters.
    uncertain : tuple of Uncertain
    nominal_p : numpy.ndarray, shape (len(p),)
        The controller's parameters p_0 (the spec's values).
    directions : numpy.ndarray, shape (len(p), len(uncertain))
        D of the module docstring.
    """

    spec: RobotSpec
    uncertain: tuple
    nominal_p: np.ndarray
    directions: np.ndarray

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(u.name for u in self.uncertain)

    @property
    def nominal(self) -> np.ndarray:
        return np.array([u.nominal for u in self.uncertain])

    def plant_parameters(self, theta) -> np.ndarray:
        """p(theta), shape (..., len(p)), for theta of shape (..., len(uncertain))."""
        theta = np.asarray(theta, float)
        return self.nominal_p + (theta - self.nominal) @ self.directions.T


def _body_parameter(kind: str, index: int) -> str:
    return f"{'body' if kind in ('mass', 'inertia') else 'joint'}{index + 1}_{kind}"


def _number(expr, spec: RobotSpec) -> float:
    return float(sp.sympify(expr).xreplace(spec.parameter_values))


def _with_body_parameters(spec: RobotSpec, wanted: list) -> tuple[RobotSpec, dict]:
    """``spec`` with each (kind, joint index) of ``wanted`` made a new parameter; returns the
    spec and {(kind, index): (parameter name, nominal value)}."""
    joints = list(spec.joints)
    added, made = [], {}
    for kind, index in wanted:
        if (kind, index) in made:
            continue
        name = _body_parameter(kind, index)
        if name in spec.symbols:
            raise UsageError(f"--uncertain: {spec.source} already has a parameter {name!r}, the name ctgen gives "
                             f"the uncertain {kind} of joint {index + 1}; rename the parameter")
        symbol = sp.Symbol(name, real=True)
        joint = joints[index]
        if kind == "inertia":
            nominal = 1.0
            joints[index] = replace(joint, inertia=joint.inertia * symbol)
        else:
            nominal = _number(getattr(joint, kind), spec)
            joints[index] = replace(joint, **{kind: symbol})
        added.append((name, symbol, nominal))
        made[(kind, index)] = (name, nominal)
    if not added:
        return spec, made
    return replace(spec, joints=tuple(joints),
                   parameters=spec.parameters + tuple((n, v) for n, _, v in added),
                   symbols={**spec.symbols, **{n: s for n, s, _ in added}}), made


def _axis(spec: RobotSpec, index: int) -> np.ndarray:
    axis = np.array([_number(a, spec) for a in spec.joints[index].axis])
    return axis / np.linalg.norm(axis)


def resolve(spec: RobotSpec, ranges: list) -> UncertainModel:
    """The spec with every uncertain quantity as a parameter, and each quantity's direction.

    Parameters
    ----------
    spec : RobotSpec
    ranges : list of UncertainRange

    Raises
    ------
    UsageError
        For an unknown name, a name given twice, a range that does not contain the nominal
        value, a body name on an explicit-dynamics spec, or the payload's own body named
        by ``<link>.mass``/``.inertia`` on a spec that carries a payload.
    """
    names = [r.name for r in ranges]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise UsageError(f"--uncertain {quoted(twice[0])}: given twice")
    parameter_names = [k for k, _ in spec.parameters]
    wanted, payload_wanted = [], False
    kinds = {}
    for r in ranges:
        head, _, kind = r.name.rpartition(".")
        if r.name in parameter_names:
            kinds[r.name] = ("parameter", None)
        elif head == "payload" and kind in PAYLOAD_UNITS:
            payload_wanted = True
            kinds[r.name] = ("payload", kind)
        elif head and kind in BODY_UNITS:
            if spec.explicit is not None:
                raise UsageError(f"--uncertain {quoted(r.name)}: {spec.source} gives its dynamics explicitly and has "
                                 f"no bodies or joints to perturb; its parameters are: {', '.join(parameter_names)}")
            index = body_index(spec, head)
            if index is None:
                known = ", ".join(dict.fromkeys(x for j in spec.joints for x in (j.name, j.link) if x))
                raise UsageError(f"--uncertain {quoted(r.name)}: no joint or link named {quoted(head)} "
                                 f"(known: {quoted(known, 400)})")
            if kind in ("mass", "inertia") and spec.payload is not None and spec.joints[index].name == spec.payload.link:
                raise UsageError(f"--uncertain {quoted(r.name)}: this body carries the spec's payload, whose numbers "
                                 "are merged into it; perturb payload.mass/com/inertia instead")
            wanted.append((kind, index))
            kinds[r.name] = ("body", (kind, index))
        else:
            listed = ", ".join(parameter_names) if parameter_names else "none"
            raise UsageError(f"--uncertain {quoted(r.name)}: not a spec parameter (known: {quoted(listed, 300)}), "
                             "payload.mass/com/inertia, <link>.mass, <link>.inertia, <joint>.viscous or "
                             "<joint>.coulomb")
    out, made = _with_body_parameters(spec, wanted)
    if payload_wanted and out.payload is None:
        if out.explicit is not None:
            raise UsageError(f"--uncertain payload.*: {spec.source} gives its dynamics explicitly and has no body "
                             "to carry a payload")
        out = attach(out, zero_payload(out), out.source, "--uncertain")
    values = dict(out.parameters)
    order = [k for k, _ in out.parameters]
    resolved = []
    for r in ranges:
        kind, detail = kinds[r.name]
        if kind == "parameter":
            direction, nominal, unit = {r.name: 1.0}, values[r.name], _PARAMETER_UNITS.get(r.name, "")
        elif kind == "body":
            name, nominal = made[detail]
            direction, unit = {name: 1.0}, BODY_UNITS[detail[0]]
        elif detail == "mass":
            direction, nominal, unit = {"payload_mass": 1.0}, values["payload_mass"], "kg"
        elif detail == "com":
            axis = _axis(out, body_index(out, out.payload.link))
            centre = np.array([values[f"payload_c{a}"] for a in "xyz"])
            direction = {f"payload_c{a}": float(v) for a, v in zip("xyz", axis) if v != 0.0}
            nominal, unit = float(centre @ axis), "m"
        else:
            moments = [values[f"payload_i{a}"] for a in ("xx", "yy", "zz")]
            direction = {f"payload_i{a}": 1.0 for a in ("xx", "yy", "zz")}
            nominal, unit = float(np.mean(moments)), "kg m^2"
        quantity = detail[0] if kind == "body" else detail
        if kind != "parameter" and quantity in NON_NEGATIVE and r.low < 0:
            raise UsageError(f"--uncertain {r.name}={r.low:g}:{r.high:g}: a {quantity} cannot be negative")
        if not r.low <= nominal <= r.high:
            raise UsageError(f"--uncertain {r.name}={r.low:g}:{r.high:g}: the range must contain the controller's "
                             f"nominal value {nominal:g} {unit}".rstrip())
        resolved.append(Uncertain(r.name, r.low, r.high, nominal, unit, direction))
    directions = np.zeros((len(order), len(resolved)))
    for k, u in enumerate(resolved):
        for name, value in u.direction.items():
            directions[order.index(name), k] = value
    return UncertainModel(out, tuple(resolved), np.array([values[k] for k in order]), directions)

