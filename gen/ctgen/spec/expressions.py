"""Spec stage helper: parse the arithmetic expressions a spec may use for a number.

A spec field that takes a number also takes a string such as ``"a1"``, ``"-g"`` or
``"m2 + payload"``, written in terms of the spec's named parameters. The string is parsed
with Python's :mod:`ast` (never ``eval``) into a sympy expression whose free symbols are
parameter symbols, so that the derivation can keep parameters symbolic.

Input is hostile until checked: before sympy builds anything, an expression's text, its
syntax tree and, with the nominal parameter values at hand, the double-precision value of
every sub-expression are held within the limits below. sympy evaluates numbers exactly
(``9**9**9`` is a 370-million-digit integer it would compute for minutes), so a power is
built only once its exponent is small and its value known to be in range.
"""

from __future__ import annotations

import ast
import cmath
import math
from collections.abc import Mapping

import sympy as sp

from ctgen.common.errors import SpecError
from ctgen.common.text import quoted

#: Functions a spec expression may call, and their sympy counterparts.
FUNCTIONS = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "sqrt": sp.sqrt,
    "exp": sp.exp,
}
#: The same functions in double precision, for the bounds checks (complex, like sympy's).
_NUMERIC_FUNCTIONS = {
    "sin": cmath.sin,
    "cos": cmath.cos,
    "tan": cmath.tan,
    "sqrt": cmath.sqrt,
    "exp": cmath.exp,
}
#: Names every expression may use besides the parameters.
CONSTANTS = {"pi": sp.pi}
_NUMERIC_CONSTANTS = {"pi": math.pi}

#: Longest expression text (characters). The longest in the built-in specs is under 200 (a
#: row of Egeland's explicit model); a longer one is generated, and Python's parser
#: recurses per operator (5000 terms overflow its stack).
MAX_EXPRESSION_LENGTH = 1000
#: Most syntax-tree nodes (names, numbers, operations, calls) in one expression; the
#: built-in specs need at most 150.
MAX_EXPRESSION_NODES = 1000
#: Deepest nesting of operations in one expression; the built-in specs need 15. It bounds
#: the recursion of the conversion to sympy, far below Python's recursion limit.
MAX_EXPRESSION_DEPTH = 100
#: Largest magnitude of an exponent (as written, and after sympy folds ``(x**a)**b``):
#: arm formulas square and cube; a large exponent only stacks powers into numbers of
#: millions of digits, which sympy computes exactly.
MAX_EXPONENT = 64
#: Largest magnitude of any sub-expression at the nominal parameters: double precision
#: ends at 1.8e308, and 1e300 leaves room for one more operation before it overflows.
MAX_INTERMEDIATE = 1e300
#: Largest spec quantity in magnitude (kg, m, kg m^2, N m s/rad, m/s^2, ...): no arm comes
#: within 100 orders of it (the observable universe is 1e53 kg and 1e27 m), and the checks
#: square such numbers (the inertia's eigenvalues, the parallel-axis theorem) in doubles,
#: which overflow beyond 1.3e154.
MAX_MAGNITUDE = 1e150
#: Smallest nonzero magnitude of a spec number, literal or evaluated: below 2.2e-308
#: doubles are subnormal, 100 times slower in every operation (a derivation then takes
#: minutes), and nothing physical is that small; 1e-300 keeps products of two spec numbers
#: normal or zero.
MIN_MAGNITUDE = 1e-300
#: Most bits in an exact rational number an expression builds (numerator plus
#: denominator): a double has 53; more come only from stacking powers of exact fractions,
#: and 4096 keeps every such number cheap and printable (Python prints at most 4300 digits).
MAX_EXACT_BITS = 4096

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


def magnitude_problem(value) -> str | None:
    """Why a number read from a spec (TOML, URDF, an expression's nominal value) is out of
    range, or None: it must be a finite double, at most MAX_MAGNITUDE in magnitude, and 0
    or at least MIN_MAGNITUDE."""
    if isinstance(value, int) and not isinstance(value, bool):
        try:
            value = float(value)
        except OverflowError:
            digits = int(value.bit_length() * math.log10(2)) + 1
            return f"must be a finite number, got an integer of about {digits} digits (beyond double precision)"
    if not math.isfinite(value):
        return f"must be a finite number, got {value}"
    if abs(value) > MAX_MAGNITUDE:
        return (f"must be at most {MAX_MAGNITUDE:g} in magnitude (far beyond any physical arm, and near "
                f"where its square overflows double precision), got {value:.6g}")
    if value != 0 and abs(value) < MIN_MAGNITUDE:
        return (f"must be 0 or at least {MIN_MAGNITUDE:g} in magnitude (smaller numbers are subnormal "
                f"doubles, physically zero and very slow to compute with), got {value:.6g}")
    return None


def _shape_problem(tree: ast.AST) -> str | None:
    """Why a parsed expression is too big (MAX_EXPRESSION_NODES, MAX_EXPRESSION_DEPTH), or
    None; iterative, so that a tree too deep to recurse over is measured all the same."""
    nodes = 0
    stack = [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, ast.expr):
            nodes += 1
            depth += 1
            if nodes > MAX_EXPRESSION_NODES:
                return f"has more than {MAX_EXPRESSION_NODES} terms and operations"
            if depth > MAX_EXPRESSION_DEPTH:
                return (f"is nested more than {MAX_EXPRESSION_DEPTH} operations deep (a sum or product "
                        "of n terms nests n - 1 deep)")
        stack.extend((child, depth) for child in ast.iter_child_nodes(node))
    return None


def exact_bits(value: sp.Expr) -> int:
    """Bits of an exact rational (numerator plus denominator), 0 for anything else."""
    if isinstance(value, sp.Rational):
        return int(value.p).bit_length() + int(value.q).bit_length()
    return 0


def _log2_size(value: sp.Rational) -> float:
    """About how many bits each unit of exponent adds to a power of an exact rational."""
    return sum(math.log2(abs(int(k))) for k in (value.p, value.q) if k)


def parse_expression(
    text: str, symbols: Mapping[str, sp.Symbol], source: str, field: str,
    values: Mapping[sp.Symbol, float] | None = None,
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
    values : mapping of sympy.Symbol to float, optional
        Nominal values of (some of) the symbols. Every sub-expression whose value is then
        known, and every constant one, is evaluated in double precision and must stay
        within MAX_INTERMEDIATE and MIN_MAGNITUDE (or be 0) before sympy builds it.

    Raises
    ------
    SpecError
        On a syntax error, an unknown name, an operation outside plain arithmetic, or an
        expression beyond the limits above (length, size, depth, exponent, magnitude).
    """
    values = values or {}
    if not isinstance(text, str):
        raise SpecError(source, field, f"must be an expression string, got {type(text).__name__}")
    if len(text) > MAX_EXPRESSION_LENGTH:
        raise SpecError(source, field, f"expression is {len(text)} characters long, more than the "
                                       f"{MAX_EXPRESSION_LENGTH} allowed: {quoted(text)}")
    body = text.strip()
    try:
        tree = ast.parse(body, mode="eval")
    except (SyntaxError, ValueError):  # ValueError: a NUL character
        raise SpecError(source, field, f"cannot parse expression {quoted(text)}") from None
    except (RecursionError, MemoryError):
        raise SpecError(source, field, f"expression is nested too deeply to parse: {quoted(text)}") from None
    problem = _shape_problem(tree)
    if problem:
        raise SpecError(source, field, f"expression {problem}: {quoted(text)}")

    def fail(problem: str):
        raise SpecError(source, field, f"{problem} in expression {quoted(text)}")

    def part(node: ast.AST) -> str:
        """The text of a sub-expression, for a message."""
        return quoted(ast.get_source_segment(body, node) or ast.unparse(node), 40)

    def where(node: ast.AST) -> str:
        uses = any(isinstance(n, ast.Name) and n.id in symbols for n in ast.walk(node))
        return " at the nominal parameters" if uses else ""

    def bounded(node: ast.AST, compute, may_vanish: bool = True) -> complex:
        """``compute()`` in double precision, checked against MAX_INTERMEDIATE and
        MIN_MAGNITUDE; ``may_vanish`` False says an exact 0 would be an underflow."""
        try:
            value = complex(compute())
            size = abs(value)
        except ZeroDivisionError:
            fail(f"{part(node)} divides by zero{where(node)}")
        except (OverflowError, ValueError):
            size = math.inf
        if not math.isfinite(size) or size > MAX_INTERMEDIATE:
            fail(f"{part(node)} exceeds {MAX_INTERMEDIATE:g} in magnitude{where(node)}")
        if (size == 0 and not may_vanish) or 0 < size < MIN_MAGNITUDE:
            fail(f"{part(node)} is below {MIN_MAGNITUDE:g} in magnitude (subnormal){where(node)}")
        return value

    def exact_checked(node: ast.AST, result: sp.Expr) -> sp.Expr:
        if exact_bits(result) > MAX_EXACT_BITS:
            fail(f"{part(node)} is an exact fraction of more than {MAX_EXACT_BITS} bits")
        if (isinstance(result, sp.Pow) and result.exp.is_Number and abs(result.exp) > MAX_EXPONENT
                and result.base.free_symbols):  # sympy folded (x**a)**b into one power
            fail(f"{part(node)} raises parameters to the power {quoted(str(result.exp), 30)}, beyond "
                 f"±{MAX_EXPONENT}")
        return result

    def convert(node: ast.AST) -> tuple[sp.Expr, complex | None]:
        """(sympy expression, double-precision value or None when a symbol's value is unknown)."""
        if isinstance(node, ast.Expression):
            return convert(node.body)
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                fail(f"{quoted(repr(node.value), 40)} is not a number")
            if isinstance(node.value, float) and not math.isfinite(node.value):
                fail("a non-finite number")
            number = bounded(node, lambda: node.value)
            return number_to_sympy(node.value), number
        if isinstance(node, ast.Name):
            if node.id in symbols:
                symbol = symbols[node.id]
                value = values.get(symbol)
                return symbol, (None if value is None else bounded(node, lambda: value))
            if node.id in CONSTANTS:
                return CONSTANTS[node.id], _NUMERIC_CONSTANTS[node.id]
            known = ", ".join(sorted(symbols)) or "none"
            if len(known) > 200:
                known = known[:known.rfind(", ", 0, 200)] + f", ... ({len(symbols)} in all)"
            raise SpecError(source, field, f"unknown parameter {quoted(node.id, 40)} (parameters: {known})")
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            operand, number = convert(node.operand)
            if isinstance(node.op, ast.USub):
                return -operand, (None if number is None else -number)
            return operand, number
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            (left, a), (right, b) = convert(node.left), convert(node.right)
            operation = _BINARY[type(node.op)]
            power = isinstance(node.op, ast.Pow)
            if power and b is not None and abs(b) > MAX_EXPONENT and left.free_symbols:
                fail(f"the exponent {part(node.right)} of a power of parameters is beyond ±{MAX_EXPONENT}")
            number = None
            if a is not None and b is not None:
                # a product, quotient or power of nonzero numbers that comes out 0 underflowed
                vanishes = (not isinstance(node.op, (ast.Mult, ast.Div, ast.Pow)) or a == 0
                            or (isinstance(node.op, ast.Mult) and b == 0))
                number = bounded(node, lambda: operation(a, b), may_vanish=vanishes)
            # sympy computes a rational power of a rational exactly: bound its size before it does
            if (power and isinstance(left, sp.Rational) and isinstance(right, sp.Rational)
                    and _log2_size(left) * abs(float(right)) > MAX_EXACT_BITS):
                fail(f"{part(node)} would be an exact fraction of more than {MAX_EXACT_BITS} bits")
            return exact_checked(node, operation(left, right)), number
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in FUNCTIONS
            and len(node.args) == 1
            and not node.keywords
        ):
            name = node.func.id
            argument, a = convert(node.args[0])
            number = None
            if a is not None:
                number = bounded(node, lambda: _NUMERIC_FUNCTIONS[name](a),
                                 may_vanish=name != "exp" and not (name == "sqrt" and a != 0))
            return exact_checked(node, FUNCTIONS[name](argument)), number
        fail(f"unsupported {type(node).__name__.lower()}")

    return convert(tree)[0]
