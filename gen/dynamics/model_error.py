"""Dynamics, model error: scale parameters on M and N, so the C simulator runs mismatched loops.

``ctgen generate SPEC --symbolic-params --model-error`` appends to the parameter vector p
one scale per entry of M on and above the diagonal, ``mc_<i><j>`` (1-based, applied to
M_ij and M_ji), and one per row of N, ``nc_<i>``, all with nominal value 1:

    M(q; p) -> mc .* M(q; p),   N(q, dq; p) -> nc .* N(q, dq; p)   (G and C likewise).

The plant is simulated with the nominal p (every scale 1: the true arm) and the
controller with its own p (``ctgen_sim --ctrl-p``, or ``ctgen simulate --ctrl-param``), so one
generated file covers the paper's model errors: alpha and beta on entries of M_C
(``mc_11 = alpha``, ``mc_23 = beta``), n_C = 0 (``nc_i = 0``: Delta n = n) and scaled
physical parameters, in any combination.
"""

from __future__ import annotations

import dataclasses

import sympy as sp

from ctgen.common.errors import SpecError
from ctgen.dynamics.lagrange import Dynamics
from ctgen.spec.types import RobotSpec


def scale_names(n: int) -> list[str]:
    """mc_ij for i <= j, then nc_i (1-based), in the order they are appended to p."""
    return [f"mc_{i + 1}{j + 1}" for i in range(n) for j in range(i, n)] + [f"nc_{i + 1}" for i in range(n)]


def with_model_error(spec: RobotSpec, dyn: Dynamics) -> tuple[tuple, dict, Dynamics]:
    """The spec's parameters with the scales appended, their symbols, and the dynamics
    scaled by them.

    Returns
    -------
    parameters : tuple of (str, float)
        The spec's, then every scale of :func:`scale_names` with nominal value 1.
    symbols : dict of str to sympy.Symbol
    scaled : Dynamics

    Raises
    ------
    SpecError
        If a spec parameter already has one of the scale names.
    """
    n = dyn.nq
    names = scale_names(n)
    taken = sorted(set(names) & set(spec.symbols))
    if taken:
        raise SpecError(spec.source, f"parameters.{taken[0]}", "clashes with a model-error scale name (--model-error)")
    symbols = {name: sp.Symbol(name, real=True) for name in names}
    mc = sp.zeros(n, n)
    for i in range(n):
        for j in range(i, n):
            mc[i, j] = mc[j, i] = symbols[f"mc_{i + 1}{j + 1}"]
    nc = sp.Matrix([symbols[f"nc_{i + 1}"] for i in range(n)])

    def rows(vector: sp.Matrix) -> sp.Matrix:
        return sp.Matrix([nc[i] * vector[i] for i in range(n)])

    M = dyn.M.multiply_elementwise(mc)
    C = sp.Matrix(n, n, lambda i, j: nc[i] * dyn.C[i, j])
    scaled = dataclasses.replace(
        dyn, parameters=(*dyn.parameters, *symbols.values()), M=M, C=C,
        V=rows(dyn.V), G=rows(dyn.G), F=rows(dyn.F), N=rows(dyn.N),
        kinetic=(dyn.dq.T * M * dyn.dq)[0, 0] / 2,
    )
    parameters = (*spec.parameters, *((name, 1.0) for name in names))
    return parameters, {**spec.symbols, **symbols}, scaled
