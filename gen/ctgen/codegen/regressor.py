"""Codegen, regressor: the parameter regressors, one builder per quantity.

``<r>_regressor(q, dq, ddq) -> Y`` with tau = Y theta exactly (theta: the standard
parameters of :mod:`ctgen.dynamics.regressor`), and ``<r>_regressor_base(q, dq, ddq) -> Y_b``
with tau = Y_b beta (beta: the base parameters of :mod:`ctgen.dynamics.base_parameters`);
the Slotine-Li regressors ``<r>_regressor_sl(q, dq, dqr, ddqr) -> Yr`` and
``<r>_regressor_sl_base``, Yr theta = M ddqr + C(q, dq) dqr + G + F(dq), in the same columns.
The header lists every column by name, and each base column as its combination of
standard parameters. An explicit-dynamics spec has no bodies, hence no regressor.
"""

from __future__ import annotations

import casadi as ca
import sympy as sp

from ctgen.codegen.ports import GeneratedFunction, Port, dq_port, make_function, q_port, vector
from ctgen.common.text import c_comment
from ctgen.dynamics.base_parameters import BaseParameters, base_parameters
from ctgen.dynamics.regressor import (
    column_meaning,
    regressor_sx,
    slotine_li_regressor_sx,
    standard_names,
    standard_parameters,
)
from ctgen.dynamics.symbolic import SymbolicModel


def _inputs(model: SymbolicModel) -> tuple[list, ca.SX]:
    n = model.nq
    ddq = ca.SX.sym("ddq", n)
    return [(q_port(n), model.q), (dq_port(n), model.dq),
            (vector("ddq", n, "joint accelerations (rad/s^2 or m/s^2)"), ddq)], ddq


def _reference_inputs(model: SymbolicModel) -> tuple[list, ca.SX, ca.SX]:
    n = model.nq
    dqr, ddqr = ca.SX.sym("dqr", n), ca.SX.sym("ddqr", n)
    return [(q_port(n), model.q), (dq_port(n), model.dq),
            (vector("dqr", n, "reference velocity (rad/s or m/s), e.g. dq_d + Lambda e"), dqr),
            (vector("ddqr", n, "reference acceleration (rad/s^2 or m/s^2), e.g. ddq_d + Lambda de"), ddqr)], dqr, ddqr


def _column_lines(entries: list[str]) -> str:
    return "".join(f"\n *     {k:>3}  {entry}" for k, entry in enumerate(entries))


def model_base_parameters(model: SymbolicModel) -> BaseParameters:
    """The base parameters of the model's chain at the nominal parameter values."""
    return base_parameters(model.chain, model.nominal_values)


def base_columns(Y: ca.SX, base: BaseParameters) -> ca.SX:
    """The columns of a regressor (Y or the Slotine-Li Yr, the columns of theta) for the base
    parameters beta, in their order."""
    return ca.horzcat(*(Y[:, j] for j in base.independent))


def regressor_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    inputs, ddq = _inputs(model)
    Y = regressor_sx(model.chain, model.algebra, ddq)
    names = standard_names(n)
    doc = ("Parameter regressor: tau = Y theta exactly (inverse dynamics, linear in the standard "
           "parameters theta; the Jacobian in theta of Newton-Euler run with theta as symbols). Per moving body, in the "
           "frame of the joint that moves it: m, m c (first moment), inertia about the frame's origin "
           "(Pinocchio's order); then per joint viscous friction, Coulomb friction, armature. "
           "Columns of Y (entries of theta):" + _column_lines([f"{k}: {column_meaning(k)}" for k in names]))
    return make_function(model, "regressor", inputs,
                         [(Port("Y", n, len(names), "regressor, columns listed above"), Y)], doc)


def base_regressor_function(model: SymbolicModel, base: BaseParameters) -> GeneratedFunction:
    n = model.nq
    inputs, ddq = _inputs(model)
    Y_b = base_columns(regressor_sx(model.chain, model.algebra, ddq), base)
    how = ("exact in the spec's parameters" if base.exact
           else "coefficients in double precision at the nominal parameters")
    doc = (f"Base regressor: tau = Y_b beta, Y_b = the columns of Y for the {base.count} base parameters "
           f"beta below, each a combination of standard parameters ({how}); the others are not "
           "identifiable from joint torques. Columns of Y_b:"
           + _column_lines([f"{c_comment(name)} = {c_comment(text)}"  # spec parameter names: c_comment
                                          for name, text in zip(base.names, base.readable())]))
    return make_function(model, "regressor_base", inputs,
                         [(Port("Y_b", n, base.count, "base regressor, columns listed above"), Y_b)], doc)


def slotine_li_function(model: SymbolicModel) -> GeneratedFunction:
    n = model.nq
    inputs, dqr, ddqr = _reference_inputs(model)
    Yr = slotine_li_regressor_sx(model.chain, model.algebra, dqr, ddqr)
    doc = ("Slotine-Li regressor: Yr theta = M(q) ddqr + C(q, dq) dqr + G(q) + F(dq), C the Christoffel "
           "Coriolis matrix of <r>_C (dM/dt - 2C skew-symmetric), F = fv dq + fc sign(dq); the columns "
           "(entries of theta) of <r>_regressor. With dqr = dq and ddqr = ddq it is the regressor Y.")
    return make_function(model, "regressor_sl", inputs,
                         [(Port("Yr", n, len(standard_names(n)), "Slotine-Li regressor, columns of Y"), Yr)], doc)


def base_slotine_li_function(model: SymbolicModel, base: BaseParameters) -> GeneratedFunction:
    n = model.nq
    inputs, dqr, ddqr = _reference_inputs(model)
    Yr_b = base_columns(slotine_li_regressor_sx(model.chain, model.algebra, dqr, ddqr), base)
    doc = (f"Base Slotine-Li regressor: Yr_b beta = M(q) ddqr + C(q, dq) dqr + G(q) + F(dq), the columns "
           f"of Yr for the {base.count} base parameters beta of <r>_regressor_base, in its order.")
    return make_function(model, "regressor_sl_base", inputs,
                         [(Port("Yr_b", n, base.count, "base Slotine-Li regressor, columns of Y_b"), Yr_b)], doc)


def theta_function(model: SymbolicModel) -> GeneratedFunction:
    """``<r>_theta([p]) -> theta``: the model's own standard parameters, the start of an
    adaptive law's estimate (the runtime's binding calls it with the controller's p)."""
    n = model.nq
    theta = model.algebra.constant(sp.Matrix(standard_parameters(model.chain)))
    doc = ("The model's standard parameters theta (at p, with --symbolic-params), in <r>_regressor's columns: "
           "tau = Y theta = id. The adaptive laws' estimate theta_hat starts here.")
    return make_function(model, "theta", [], [(vector("theta", len(standard_names(n)), "standard parameters, "
                                                      "<r>_regressor's columns"), theta)], doc)


def regressor_functions(model: SymbolicModel) -> list[GeneratedFunction]:
    """regressor, regressor_base, the Slotine-Li regressor_sl, regressor_sl_base and theta,
    or none for an explicit-dynamics model (no bodies)."""
    if model.chain is None:
        return []
    base = model_base_parameters(model)
    return [regressor_function(model), base_regressor_function(model, base), slotine_li_function(model),
            base_slotine_li_function(model, base), theta_function(model)]
