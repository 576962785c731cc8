"""Spec stage helper: parse the arithmetic expressions a spec may use for a number.

A spec field that takes a number also takes a string such as ``"a1"``, ``"-g"`` or
``"m2 + payload"``, written in terms of the spec's named parameters. The string is parsed
with Python's :mod:`ast` (never ``eval``) into a sympy expression whose free symbols are
parameter symbols, so that the derivation can keep parameters symbolic.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Mapping

import sympy as sp

from ctgen.common.errors import SpecError

#: Functions a spec expression may call, and their sympy counterparts.
FUNCTIONS = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "sqrt": sp.sqrt,
    "exp": sp.exp,
}
#: Names every expression may use besides the parameters.
CONSTANTS = {"pi": sp.pi}

_BINARY = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}


def number_to_sympy(value: float | int) -> sp.Expr:
    """Exact sympy number for a TOML number: integers stay integers, floats keep all 53 bits."""
    if isinstance(value, bool):
        raise TypeError("a boolean is not a number")
    if isinstance(value, int):
        return sp.Integer(value)
    # sympy.Float from a Python float at the default 15 digits keeps the exact 53-bit value.
    return sp.Integer(int(value)) if value.is_integer() else sp.Float(value)


def parse_expression(
    text: str, symbols: Mapping[str, sp.Symbol], source: str, field: str
) -> sp.Expr:
    """Parse ``text`` into a sympy expression over the parameter ``symbols``.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"-g"`` or ``"0.5*a1"``.
    symbols : mapping of str to sympy.Symbol
        The spec's parameters by name.
    source, field : str
        Where the text came from, for the error message.

    Raises
    ------
    SpecError
        On a syntax error, an unknown name or an operation outside plain arithmetic.
    """
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise SpecError(source, field, f"cannot parse expression {text!r}") from None

    def fail(problem: str):
        raise SpecError(source, field, f"{problem} in expression {text!r}")

    def convert(node: ast.AST) -> sp.Expr:
        if isinstance(node, ast.Expression):
            return convert(node.body)
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                fail(f"{node.value!r} is not a number")
            if not math.isfinite(node.value):
                fail("a non-finite number")
            return number_to_sympy(node.value)
        if isinstance(node, ast.Name):
            if node.id in symbols:
                return symbols[node.id]
            if node.id in CONSTANTS:
                return CONSTANTS[node.id]
            known = ", ".join(sorted(symbols)) or "none"
            raise SpecError(
                source, field, f"unknown parameter {node.id!r} (parameters: {known})"
            )
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            operand = convert(node.operand)
            return -operand if isinstance(node.op, ast.USub) else operand
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](convert(node.left), convert(node.right))
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in FUNCTIONS
            and len(node.args) == 1
            and not node.keywords
        ):
            return FUNCTIONS[node.func.id](convert(node.args[0]))
        fail(f"unsupported {type(node).__name__.lower()}")

    return convert(tree)
