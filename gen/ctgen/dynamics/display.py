"""Dynamics, display: readable and LaTeX printing of derived dynamics and base parameters (``ctgen derive``)."""

from __future__ import annotations

import sympy as sp

from ctgen.common.errors import UsageError
from ctgen.dynamics.base_parameters import COEFFICIENT_DIGITS, base_parameters
from ctgen.dynamics.chain import chain_from_spec
from ctgen.dynamics.regressor import standard_values
from ctgen.dynamics.symbolic import display_dynamics
from ctgen.spec.types import RobotSpec


def _section(title: str, matrix: sp.Matrix, latex: bool) -> str:
    if latex:
        return f"% {title}\n{sp.latex(matrix)}\n"
    return f"{title} =\n{sp.pretty(matrix, use_unicode=False)}\n"


def dynamics_text(spec: RobotSpec, latex: bool = False) -> str:
    """M, V, G, F and N of ``spec`` in terms of q1..qn, dq1..dqn and the named parameters."""
    dyn = display_dynamics(spec)  # simplified when small: simplifying large arms takes minutes
    header = (
        f"% {spec.name}: M(q) qdd + V(q, dq) + F(dq) + G(q) = tau\n"
        if latex
        else f"{spec.name}: M(q) qdd + V(q, dq) + F(dq) + G(q) = tau, N = V + F + G\n"
        "joints: " + ", ".join(f"q{i + 1} = {j.name}" for i, j in enumerate(spec.joints)) + "\n"
        "parameters: " + ", ".join(f"{k} = {v:g}" for k, v in spec.parameters) + "\n"
    )
    parts = [("M", dyn.M), ("V", dyn.V), ("G", dyn.G), ("F", dyn.F), ("N", dyn.N)]
    return header + "\n".join(_section(title, m, latex) for title, m in parts)


def base_parameters_text(spec: RobotSpec, latex: bool = False) -> str:
    """The base parameters of ``spec`` (``ctgen derive --base-parameters``): each as its
    combination of standard parameters, with its nominal value, then the standard
    parameters that have no effect on the torque.

    Raises
    ------
    UsageError
        For an explicit-dynamics spec, which has no bodies and hence no regressor.
    """
    if spec.explicit is not None:
        raise UsageError(f"{spec.source}: an explicit-dynamics spec gives M directly and has no bodies, "
                         "hence no parameter regressor and no base parameters")
    chain = chain_from_spec(spec)
    base = base_parameters(chain, spec.parameter_values)
    nominal = base.projection(spec.parameter_values) @ standard_values(chain, spec.parameter_values)
    how = ("exact in the spec's parameters" if base.exact
           else f"coefficients in double precision, printed to {COEFFICIENT_DIGITS} digits")
    summary = (f"{spec.name}: {base.count} base parameters of {len(base.standard)} standard "
               f"({how}); tau = Y_b beta, Y_b = the columns of Y of the parameters named first")
    unidentifiable = ", ".join(base.unidentifiable()) or "none"
    if latex:
        rows = [f"\\beta_{{{k + 1}}} &= {sp.latex(e)} && ({value:.6g})"
                for k, (e, value) in enumerate(zip(base.expressions(), nominal))]
        return (f"% {summary}\n\\begin{{align*}}\n" + " \\\\\n".join(rows) + "\n\\end{align*}\n"
                f"% not identifiable (no effect on tau): {unidentifiable}\n")
    width = max(len(name) for name in base.names)
    lines = [summary,
             ("standard parameters: per body i, in the frame of joint i: m, m c (mx, my, mz), inertia about "
              "the frame origin (Ixx .. Izz); per joint: fv (viscous), fc (Coulomb), Ia (armature)"),
             *(f"  {name:<{width}} = {text}   [nominal {value:.6g}]"
               for name, text, value in zip(base.names, base.readable(), nominal)),
             f"not identifiable (no effect on tau): {unidentifiable}"]
    return "\n".join(lines) + "\n"
