"""Spec, explicit dynamics: the ``[dynamics]`` table of a spec, validated.

Besides a kinematic chain, a spec may give an arm's dynamics directly, as expressions in
the joint positions ``q1..qn``, velocities ``dq1..dqn`` and the named parameters, in one
of two forms (``[dynamics] form = ...``):

``"mass_matrix"``
    ``M`` (n x n) and the nonlinear vector, with a declared sign convention: either
    ``convention = "M qdd = n + tau"`` with ``n = [...]`` (Egeland 1986, eq. 44) or
    ``convention = "M qdd + N = tau"`` with ``N = [...]`` (ctgen's own, docs/contracts.md, "Calling convention").
``"lagrangian"``
    ``T`` (kinetic energy, quadratic in dq) and ``V`` (potential energy, a function of
    q); then M = d^2 T / d dq^2, V(q, dq) by the Christoffel symbols of M and
    G = dV/dq, so the model is consistent by construction.

Either way :mod:`ctgen.dynamics.explicit` turns it into the same
:class:`ctgen.dynamics.lagrange.Dynamics` a chain gives, so lowering, the function set and
emission run unchanged. A mass-matrix model is taken as written, even when it is
physically inconsistent (``ctgen audit`` says where): G is N(q, 0), the velocity terms
are N(q, dq) - N(q, 0) (friction included there), and C is the Christoffel matrix of
the given M, which reproduces those velocity terms only when the model is consistent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ctgen.common.text import quoted
from ctgen.spec.types import JointSpec, joint_symbols

FORMS = ("mass_matrix", "lagrangian")
#: The two sign conventions a mass-matrix model may declare, and the key of its vector.
CONVENTIONS = {"M qdd = n + tau": "n", "M qdd + N = tau": "N"}
#: Joint range (rad) over which M is checked positive definite when none is given.
DEFAULT_RANGE = (-math.pi, math.pi)

_DYNAMICS_KEYS = {"form", "convention", "M", "n", "N", "T", "V"}
_JOINT_KEYS = {"name", "type", "range"}


@dataclass(frozen=True)
class ExplicitDynamics:
    """The validated ``[dynamics]`` table of a spec.

    Attributes
    ----------
    form : {"mass_matrix", "lagrangian"}
    convention : str or None
        One of CONVENTIONS for the mass-matrix form, None for a Lagrangian.
    M : sympy.Matrix, shape (n, n), or None
        As written (kg m^2); None for a Lagrangian.
    nonlinear : sympy.Matrix, shape (n, 1), or None
        ``n`` or ``N`` as written, in the declared convention (N m).
    kinetic, potential : sympy.Expr or None
        T(q, dq) and V(q) of a Lagrangian (J).
    ranges : tuple of (float, float)
        Joint ranges (rad), for the positive-definiteness check of the audit.
    q, dq : sympy.Matrix, shape (n, 1)
        The symbols the expressions are written in (those of ctgen.spec.types.joint_symbols).
    """

    form: str
    convention: str | None
    M: sp.Matrix | None
    nonlinear: sp.Matrix | None
    kinetic: sp.Expr | None
    potential: sp.Expr | None
    ranges: tuple
    q: sp.Matrix
    dq: sp.Matrix

    @property
    def N(self) -> sp.Matrix:
        """The nonlinear term in ctgen's convention M qdd + N = tau (mass-matrix form)."""
        return -self.nonlinear if self.convention == "M qdd = n + tau" else self.nonlinear


def joint_variable_names(n: int) -> set:
    return {f"q{i + 1}" for i in range(n)} | {f"dq{i + 1}" for i in range(n)}


def parse_joints(validator, joints_doc) -> tuple:
    """``[[joints]]`` of an explicit spec: name, type and optional range [lo, hi] (rad).

    Returns
    -------
    (joints, ranges) : tuple of JointSpec, tuple of (float, float)
    """
    if not isinstance(joints_doc, list) or not joints_doc:
        validator.fail("joints", "missing: give one [[joints]] entry (name, type) per joint")
    joints, ranges = [], []
    zero = sp.Integer(0)
    for index, doc in enumerate(joints_doc):
        field, doc, name, kind = validator.joint_header(doc, index, _JOINT_KEYS, default_type="revolute")
        low, high = DEFAULT_RANGE
        if "range" in doc:
            low, high = (validator.nominal(e, f"{field}.range")
                         for e in validator.vector(doc["range"], f"{field}.range", 2))
            if not low < high:
                validator.fail(f"{field}.range", f"must be [low, high] with low < high, got [{low}, {high}]")
        ranges.append((low, high))
        joints.append(JointSpec(
            name=name, type=kind, placement="explicit", dh=None, origin_xyz=None, origin_rpy=None,
            axis=(zero, zero, sp.Integer(1)), mass=zero, com=(zero, zero, zero), inertia=sp.zeros(3, 3),
            viscous=zero, coulomb=zero, armature=zero,
        ))
    return tuple(joints), tuple(ranges)


def parse_dynamics(validator, table, n: int, ranges: tuple) -> ExplicitDynamics:
    """Validate ``[dynamics]`` for an arm of ``n`` joints; see the module docstring.

    Parameters
    ----------
    validator : ctgen.spec.toml._Validator
        Supplies the parameter symbols, expression parsing and error reporting.
    table : dict
        The parsed ``[dynamics]`` table.
    n : int
        Number of joints (from ``[[joints]]``).
    ranges : tuple of (float, float)
    """
    table = validator.table(table, "dynamics")
    validator.check_keys(table, _DYNAMICS_KEYS, "dynamics")
    clash = sorted(joint_variable_names(n) & set(validator.symbols))
    if clash:
        validator.fail(f"parameters.{clash[0]}", "is the name of a joint variable; rename the parameter")
    q, dq = joint_symbols(n)
    variables = {str(s): s for s in (*q, *dq)}
    form = table.get("form")
    if form not in FORMS:
        validator.fail("dynamics.form", f"must be one of {', '.join(FORMS)}, got {quoted(str(form))}")
    allowed = {"mass_matrix": {"form", "convention", "M", "n", "N"}, "lagrangian": {"form", "T", "V"}}[form]
    for key in sorted(set(table) - allowed):
        validator.fail(f"dynamics.{key}", f"not used by form {form!r} (it takes {', '.join(sorted(allowed - {'form'}))})")

    def expression(value, field: str, free: set) -> sp.Expr:
        """A spec expression that may use the joint variables in ``free`` as well."""
        saved = validator.symbols
        validator.symbols = {**saved, **{k: variables[k] for k in free}}
        try:
            expr = _expression_in(validator, value, field, variables)
        finally:
            validator.symbols = saved
        stray = sorted(str(s) for s in expr.free_symbols if str(s) in variables and str(s) not in free)
        if stray:
            validator.fail(field, f"must not depend on {', '.join(stray)}")
        return expr

    positions = {str(s) for s in q}
    everything = positions | {str(s) for s in dq}
    if form == "lagrangian":
        for key in ("T", "V"):
            if key not in table:
                validator.fail(f"dynamics.{key}", "missing (T: kinetic energy in q, dq; V: potential in q; J)")
        kinetic = expression(table["T"], "dynamics.T", everything)
        potential = expression(table["V"], "dynamics.V", positions)
        hessian = sp.hessian(kinetic, list(dq))
        if any(sp.simplify(e.diff(v)) != 0 for e in hessian for v in dq):
            validator.fail("dynamics.T", "must be a quadratic form in the joint velocities")
        return ExplicitDynamics(form, None, None, None, kinetic, potential, ranges, q, dq)

    convention = table.get("convention")
    if convention not in CONVENTIONS:
        choices = " or ".join(repr(c) for c in CONVENTIONS)
        validator.fail("dynamics.convention", f"must be {choices}, got {quoted(str(convention))}")
    key = CONVENTIONS[convention]
    other = "N" if key == "n" else "n"
    if other in table:
        validator.fail(f"dynamics.{other}", f"convention {convention!r} takes {key!r}, not {other!r}")
    if "M" not in table:
        validator.fail("dynamics.M", f"missing (the {n}x{n} inertia matrix, a list of rows)")
    rows = table["M"]
    if not (isinstance(rows, list) and len(rows) == n and all(isinstance(r, list) and len(r) == n for r in rows)):
        validator.fail("dynamics.M", f"must be a list of {n} rows of {n} entries (one per joint)")
    M = sp.Matrix([[expression(v, f"dynamics.M[{i}][{j}]", positions) for j, v in enumerate(row)]
                   for i, row in enumerate(rows)])
    if key not in table:
        validator.fail(f"dynamics.{key}", f"missing (a list of {n} expressions in q, dq)")
    values = table[key]
    if not (isinstance(values, list) and len(values) == n):
        validator.fail(f"dynamics.{key}", f"must be a list of {n} expressions (one per joint)")
    vector = sp.Matrix([expression(v, f"dynamics.{key}[{i}]", everything) for i, v in enumerate(values)])
    return ExplicitDynamics(form, convention, M, vector, None, None, ranges, q, dq)


#: Configurations (seeded, uniform in the joints' ranges, the box's corners and PROBE_STATE) at which an
#: explicit inertia matrix must be positive definite at the nominal parameters to be
#: generated (:func:`definiteness_problem`).
DEFINITENESS_POINTS = 16
#: Smallest eigenvalue of the symmetric part, relative to the largest entry, that counts
#: as positive: rounding-level ones are a singular matrix.
DEFINITENESS_FLOOR = 1e-12


def inertia_matrix(model: ExplicitDynamics) -> sp.Matrix:
    """The model's M: as given, or the Hessian of T in dq."""
    return model.M if model.form == "mass_matrix" else sp.hessian(model.kinetic, list(model.dq))


def configurations(ranges: tuple, count: int, seed: int) -> np.ndarray:
    """``count`` seeded configurations uniform in the joints' ``ranges``, then the corners
    of their box, shape (count + 2^n, n): where an inertia matrix is sampled."""
    low, high = np.array([r[0] for r in ranges]), np.array([r[1] for r in ranges])
    samples = low + (high - low) * np.random.default_rng(seed).random((count, len(ranges)))
    corners = np.array(np.meshgrid(*[[a, b] for a, b in ranges])).reshape(len(ranges), -1).T
    return np.vstack([samples, corners])


def smallest_eigenvalues(M: sp.Matrix, q: sp.Matrix, values: dict, points) -> tuple[np.ndarray, np.ndarray]:
    """At each configuration of ``points`` (K, n), with the parameters at ``values``
    ({symbol: number}): the smallest eigenvalue of M's symmetric part and M's largest
    entry in magnitude, shape (K,) each; NaN where M has no finite value there (a model
    singular at special angles only, as the reader allows)."""
    evaluate = sp.lambdify(list(q), M.xreplace(values), "numpy")
    n = len(q)
    smallest, scale = np.full(len(points), np.nan), np.full(len(points), np.nan)
    for k, point in enumerate(points):
        with np.errstate(all="ignore"):
            matrix = np.array(evaluate(*point), dtype=float).reshape(n, n)
        if np.isfinite(matrix).all():
            smallest[k] = np.linalg.eigvalsh((matrix + matrix.T) / 2)[0]
            scale[k] = np.abs(matrix).max()
    return smallest, scale


def definiteness_problem(model: ExplicitDynamics, values: dict) -> tuple[str, str] | None:
    """(field, problem) when the model's inertia matrix is not positive definite at some
    sampled configuration at the parameters ``values`` ({symbol: number}), else None. The
    spec reader keeps such a model, for ``ctgen audit`` to report; code generation refuses
    it (an all-zero or singular M generated before, and its fd divided by it)."""
    q = model.q
    probe = np.array([PROBE_STATE * (k + 1) for k in range(len(q))])  # where the reader checks finiteness
    points = np.vstack([probe, configurations(model.ranges, DEFINITENESS_POINTS, 0)])
    smallest, scale = smallest_eigenvalues(inertia_matrix(model), q, values, points)
    with np.errstate(invalid="ignore"):  # NaN (no finite value) is not a failure here
        bad = np.flatnonzero(smallest <= DEFINITENESS_FLOOR * np.maximum(scale, np.finfo(float).tiny))
    if bad.size == 0:
        return None
    k = bad[0]
    field = "dynamics.M" if model.form == "mass_matrix" else "dynamics.T"
    at = ", ".join(f"{v:.4g}" for v in points[k])
    return field, (f"the inertia matrix is not positive definite at q = [{at}] (smallest eigenvalue "
                   f"{smallest[k]:.4g} at the nominal parameters): forward dynamics and every computed-torque "
                   "law divide by it (ctgen audit reports what else is wrong)")


#: Joint state at which expressions are checked finite: generic values, so that a model
#: singular only at special angles (1/sin(q2) at 0, say) is not rejected.
PROBE_STATE = 0.3


def _expression_in(validator, value, field: str, variables: dict) -> sp.Expr:
    """validator.expression, with the joint variables at PROBE_STATE (distinct multiples)
    for the finiteness check."""
    saved = dict(validator.values)
    validator.values.update({s: PROBE_STATE * (k + 1) for k, s in enumerate(variables.values())})
    try:
        return validator.expression(value, field)
    finally:
        validator.values = saved
