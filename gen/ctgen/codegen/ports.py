"""Codegen, ports: a generated function's documented inputs and outputs, and the one
wrapper that turns SX expressions into a named CasADi Function with them.

Every function is named ``<robot>_<quantity>`` and takes dense column vectors; with
symbolic parameters each takes the parameter vector ``p`` as its last input. The table
of ports (name, shape, meaning) travels with each function so that the header documents
it.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ctgen.dynamics.symbolic import SymbolicModel


@dataclass(frozen=True)
class Port:
    """One input or output: name, shape and a line saying what it is (with units)."""

    name: str
    rows: int
    cols: int
    doc: str


@dataclass(frozen=True)
class GeneratedFunction:
    """A CasADi Function with the documentation the header prints for it."""

    quantity: str
    function: ca.Function
    inputs: tuple
    outputs: tuple
    doc: str


def vector(name: str, n: int, doc: str) -> Port:
    """A column-vector port of length ``n``."""
    return Port(name, n, 1, doc)


def q_port(n: int) -> Port:
    return vector("q", n, "joint positions (rad or m)")


def dq_port(n: int) -> Port:
    return vector("dq", n, "joint velocities (rad/s or m/s)")


def tau_port(n: int) -> Port:
    return vector("tau", n, "joint torques or forces (N m or N)")


def make_function(model: SymbolicModel, quantity: str, inputs: list, outputs: list, doc: str,
                  parameters: ca.MX | None = None) -> GeneratedFunction:
    """Wrap SX (or MX) expressions into the Function ``<robot>_<quantity>``.

    Parameters
    ----------
    model : SymbolicModel
        Supplies the robot name and, when parameters are symbolic, the input ``p``
        (appended last).
    quantity : str
    inputs, outputs : list of (Port, casadi.SX or casadi.MX)
        Outputs are densified and share common subexpressions (``casadi.cse``).
    doc : str
        One paragraph for the header.
    parameters : casadi.MX, optional
        The ``p`` of an MX function (whose inputs cannot be the model's SX ``p``).
    """
    in_ports = [port for port, _ in inputs]
    in_sx = [sx for _, sx in inputs]
    if model.p is not None:
        in_ports.append(vector("p", model.p.shape[0], "parameters, in the order listed above"))
        in_sx.append(model.p if parameters is None else parameters)
    out_ports = [port for port, _ in outputs]
    out_sx = ca.cse([ca.densify(sx) for _, sx in outputs])
    function = ca.Function(
        f"{model.robot}_{quantity}",
        in_sx,
        out_sx,
        [p.name for p in in_ports],
        [p.name for p in out_ports],
    )
    return GeneratedFunction(quantity, function, tuple(in_ports), tuple(out_ports), doc)


def with_parameters(model: SymbolicModel, function: ca.Function):
    """``function``'s call on SX with the model's p appended when parameters are symbolic
    (a generated function called inside another, whose graph is inlined)."""
    extra = [] if model.p is None else [model.p]
    return lambda *args: function(*args, *extra)


def operation_count(function: ca.Function) -> int:
    """SX instructions of ``function`` (about the operations in its C): of its expansion
    when it is built in MX, whose own instructions are calls and matrix operations."""
    if function.is_a("MXFunction"):
        return function.expand().n_instructions()
    return function.n_instructions()


def smallest(built: dict) -> GeneratedFunction:
    """The function of ``built`` (form name -> GeneratedFunction, the same quantity
    derived in several ways) with the fewest SX instructions; the first listed on a tie."""
    return min(built.values(), key=lambda f: operation_count(f.function))
