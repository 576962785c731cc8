"""Dynamics, display: readable and LaTeX printing of derived dynamics (``ctgen derive``)."""

from __future__ import annotations

import sympy as sp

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
