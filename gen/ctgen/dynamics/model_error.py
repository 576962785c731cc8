"""Dynamics, model error: scale parameters on M and N, so the C simulator runs mismatched loops.

``ctgen generate SPEC --symbolic-params --model-error`` appends to the parameter vector p
one scale per entry of M on and above the diagonal, ``mc_<i><j>`` (1-based, applied to
M_ij and M_ji), and one per row of N, ``nc_<i>``, all with nominal value 1:

    M -> mc .* M,   N -> nc .* N,   G -> nc .* G,   C -> diag(nc) C,
    id(q, dq, a) = (mc .* M) a + nc .* N.

The scales act on the lowered dynamics of either formulation (:func:`scaled_terms`), the
same SX expressions whatever derived M and N, so every function built from them (fd, id,
the control laws, their Jacobians) sees the scaled model; a recursive algorithm that
would bypass M and N (the articulated-body fd, Newton-Euler's id) is not used then.

The plant is simulated with the nominal p (every scale 1: the true arm) and the
controller with its own p (``ctgen_sim --ctrl-p``, or ``ctgen simulate --ctrl-param``), so one
generated file covers the paper's model errors: alpha and beta on entries of M_C
(``mc_11 = alpha``, ``mc_23 = beta``), n_C = 0 (``nc_i = 0``: Delta n = n) and scaled
physical parameters, in any combination.
"""

from __future__ import annotations

import casadi as ca
import sympy as sp

from ctgen.common.errors import SpecError
from ctgen.spec.types import RobotSpec


def scale_names(n: int) -> list[str]:
    """mc_ij for i <= j, then nc_i (1-based), in the order they are appended to p."""
    return [f"mc_{i + 1}{j + 1}" for i in range(n) for j in range(i, n)] + [f"nc_{i + 1}" for i in range(n)]


def with_scale_parameters(spec: RobotSpec) -> tuple[tuple, dict]:
    """The spec's parameters with the scales appended (nominal 1), and the symbols of all.

    Raises
    ------
    SpecError
        If a spec parameter already has one of the scale names.
    """
    names = scale_names(spec.nq)
    taken = sorted(set(names) & set(spec.symbols))
    if taken:
        raise SpecError(spec.source, f"parameters.{taken[0]}", "clashes with a model-error scale name (--model-error)")
    parameters = (*spec.parameters, *((name, 1.0) for name in names))
    return parameters, {**spec.symbols, **{name: sp.Symbol(name, real=True) for name in names}}


def scale_matrices(scales: ca.SX, n: int) -> tuple[ca.SX, ca.SX]:
    """mc (n x n, symmetric) and nc (n) from the entries of p that :func:`scale_names` names."""
    entries = dict(zip(scale_names(n), ca.vertsplit(scales)))
    mc = ca.SX(n, n)
    for i in range(n):
        for j in range(i, n):
            mc[i, j] = mc[j, i] = entries[f"mc_{i + 1}{j + 1}"]
    return mc, ca.vertcat(*(entries[f"nc_{i + 1}"] for i in range(n)))


def scaled_terms(M: ca.SX, C: ca.SX, G: ca.SX, N: ca.SX, mc: ca.SX, nc: ca.SX) -> tuple[ca.SX, ...]:
    """mc .* M, diag(nc) C, nc .* G, nc .* N (module docstring)."""
    return M * mc, C * ca.repmat(nc, 1, C.shape[1]), G * nc, N * nc
