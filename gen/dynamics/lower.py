"""Dynamics, lower: translate sympy expressions into CasADi SX, sharing common subexpressions.

The translation walks sympy's expression graph directly (no string round trip). sympy
first extracts common subexpressions (``sympy.cse``); each one becomes a single SX node
that every use refers to, and a memo keyed on the sympy node shares whatever cse left.
The order of traversal is sympy's canonical argument order, so the SX graph, and hence
the generated C, is the same in every run.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import casadi as ca
import sympy as sp

_UNARY = {
    sp.sin: ca.sin,
    sp.cos: ca.cos,
    sp.tan: ca.tan,
    sp.exp: ca.exp,
    sp.log: ca.log,
    sp.sign: ca.sign,
    sp.Abs: ca.fabs,
    sp.tanh: ca.tanh,
    sp.asin: ca.asin,
    sp.acos: ca.acos,
    sp.atan: ca.atan,
}


class Lowering:
    """A sympy-to-SX translator with a fixed mapping of symbols to SX expressions.

    Parameters
    ----------
    bindings : mapping of sympy.Symbol to casadi.SX or float
        What each free symbol becomes: an SX symbol (a function input) or a number (a
        parameter compiled in).
    """

    def __init__(self, bindings: Mapping[sp.Symbol, ca.SX | float]):
        self.memo: dict[sp.Basic, ca.SX] = {
            symbol: ca.SX(value) for symbol, value in bindings.items()
        }

    def __call__(self, expr: sp.Basic) -> ca.SX:
        """Translate one scalar expression; iterative, so deep expressions cannot overflow."""
        memo = self.memo
        stack = [expr]
        while stack:
            node = stack[-1]
            if node in memo:
                stack.pop()
                continue
            pending = [a for a in node.args if a not in memo]
            if pending and not node.is_Number:
                stack.extend(reversed(pending))
                continue
            stack.pop()
            memo[node] = self._node(node)
        return memo[expr]

    def _node(self, node: sp.Basic) -> ca.SX:
        memo = self.memo
        if node.is_Number or node.is_NumberSymbol:
            return ca.SX(float(node))
        if node.is_Symbol:
            raise ValueError(f"no binding for symbol {node}")
        args = [memo[a] for a in node.args]
        if node.is_Add:
            total = args[0]
            for a in args[1:]:
                total = total + a
            return total
        if node.is_Mul:
            product = args[0]
            for a in args[1:]:
                product = product * a
            return product
        if node.is_Pow:
            return _power(args[0], node.exp, args[1])
        if node.func in _UNARY:
            return _UNARY[node.func](args[0])
        if node.func == sp.atan2:
            return ca.atan2(args[0], args[1])
        raise NotImplementedError(f"cannot lower {node.func.__name__} to CasADi")

    def matrix(self, matrix: sp.Matrix) -> ca.SX:
        """Translate a sympy matrix entry by entry into a dense SX matrix."""
        rows, cols = matrix.shape
        out = ca.SX.zeros(rows, cols)
        for i in range(rows):
            for j in range(cols):
                out[i, j] = self(matrix[i, j])
        return out


def _power(base: ca.SX, exponent: sp.Expr, lowered_exponent: ca.SX) -> ca.SX:
    """base**exponent with small integer and half-integer powers as multiplications; a
    symbolic exponent (a parameter, say) as CasADi's power of the lowered exponent."""
    if exponent == 2:
        return base * base  # CasADi prints this as casadi_sq(x)
    if exponent == -1:
        return 1 / base
    if exponent == sp.Rational(1, 2):
        return ca.sqrt(base)
    if exponent == sp.Rational(-1, 2):
        return 1 / ca.sqrt(base)
    if exponent.is_Integer and 2 < abs(int(exponent)) <= 8:
        result = base
        for _ in range(abs(int(exponent)) - 1):
            result = result * base
        return result if exponent > 0 else 1 / result
    if exponent.is_Number:
        return base ** float(exponent)
    return base ** lowered_exponent


def lower_matrices(
    matrices: Sequence[sp.Matrix], bindings: Mapping[sp.Symbol, ca.SX | float]
) -> list[ca.SX]:
    """Lower several sympy matrices at once, sharing their common subexpressions.

    Parameters
    ----------
    matrices : sequence of sympy.Matrix
    bindings : mapping of sympy.Symbol to casadi.SX or float
        See :class:`Lowering`.

    Returns
    -------
    list of casadi.SX
        Dense SX matrices of the same shapes.
    """
    shapes = [m.shape for m in matrices]
    flat = [e for m in matrices for e in m]
    replacements, reduced = sp.cse(flat, symbols=sp.numbered_symbols("_cse"), order="canonical")
    lowering = Lowering(bindings)
    for symbol, expr in replacements:
        lowering.memo[symbol] = lowering(expr)
    values = [lowering(e) for e in reduced]
    out, start = [], 0
    for rows, cols in shapes:
        block = ca.SX.zeros(rows, cols)
        for k in range(rows * cols):
            # sympy's flattening is row-major; fill in the same order
            block[k // cols, k % cols] = values[start + k]
        out.append(block)
        start += rows * cols
    return out
