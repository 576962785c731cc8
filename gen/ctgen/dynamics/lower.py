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


#: Time of sin and cos of one angle (one sincos call, which gcc makes of the pair at -O2)
#: in units of one cos: 1.27 with glibc on x86-64 (``python docs/examples/trig_cost.py``).
SINCOS_COST = 1.3


def trig_cost(expressions: Sequence[sp.Expr]) -> float:
    """The libm calls ``expressions`` make, in units of one cos: every angle whose sin or
    cos appears costs 1, or SINCOS_COST when both do."""
    angles: dict[sp.Expr, set] = {}
    for expr in expressions:
        for atom in sp.sympify(expr).atoms(sp.sin, sp.cos):
            angles.setdefault(atom.args[0], set()).add(atom.func)
    return sum(SINCOS_COST if len(kinds) == 2 else 1.0 for kinds in angles.values())


def _angle_sum(func, angle: sp.Expr) -> sp.Expr:
    """sin or cos of a sum by the addition formulas, the rest of the sum in turn, so that
    only the sines and cosines of the terms remain."""
    if not angle.is_Add:
        return func(angle)
    first, rest = angle.as_two_terms()
    c1, s1 = sp.cos(first), sp.sin(first)
    c2, s2 = _angle_sum(sp.cos, rest), _angle_sum(sp.sin, rest)
    return c1 * c2 - s1 * s2 if func is sp.cos else s1 * c2 + c1 * s2


def fewer_trig_calls(matrix: sp.Matrix) -> sp.Matrix:
    """``matrix`` with the sines and cosines of sums of angles (Lagrange's cos(q1 + q2))
    expanded by the addition formulas, when that leaves fewer libm calls by
    :func:`trig_cost`; else ``matrix`` itself. A libm call costs as much as 20 to 40
    arithmetic instructions, so a few more products are cheap: planar2's N makes cos q1,
    cos(q1 + q2) and sin q2 (cost 3) or sincos q1 and sincos q2 (2.6), its G keeps its two
    cosines (2 against 2.6).
    """
    def is_sum_trig(e):
        return isinstance(e, (sp.sin, sp.cos)) and e.args[0].is_Add

    expanded = matrix.applyfunc(lambda e: e.replace(is_sum_trig, lambda t: _angle_sum(t.func, t.args[0])))
    return expanded if trig_cost(list(expanded)) < trig_cost(list(matrix)) else matrix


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
