"""Dynamics, exact arithmetic: a spec's decimals as the fractions they denote, and back.

sympy's exact algorithms (fraction-free elimination, trigsimp's searches) assume exact
coefficients. Over floating-point ones their divisions are not exact and their
cancellations do not happen: the elimination of :mod:`ctgen.dynamics.base_parameters`
never ends on ``gravity = [0, -9.81, 0]``, and trigsimp of a numeric arm with a payload
takes minutes where the same expression over fractions takes seconds. So such work runs
over fractions (9.81 -> 981/100, by the shortest text that reads back as the same double)
and its result goes back to numbers.
"""

from __future__ import annotations

import sympy as sp


def fraction(number: sp.Float) -> sp.Rational:
    """The fraction a decimal denotes, by its shortest round-trip text: 9.81 -> 981/100."""
    return sp.Rational(repr(float(number)))


def with_fractions(expr):
    """``expr`` (an expression or a matrix) with every Float replaced by :func:`fraction`,
    and whether there was one."""
    decimals = expr.atoms(sp.Float)
    return (expr.xreplace({f: fraction(f) for f in decimals}), True) if decimals else (expr, False)


def is_decimal(number: sp.Rational) -> bool:
    """Whether a fraction is a decimal's (its denominator 2^a 5^b): 981/100, 1/4, not 1/3."""
    q = int(number.q)
    for p in (2, 5):
        while q % p == 0:
            q //= p
    return q == 1


def with_decimals(expr):
    """``expr`` with the fractions :func:`with_fractions` makes (those of decimals) as
    double-precision Floats again, up to the last bit; the derivation's own fractions
    (1/3) and exponents (sqrt(x) = x**(1/2), which the lowering turns into sqrt) stay exact."""
    exponents = {p.exp for p in expr.atoms(sp.Pow)}
    return expr.xreplace({r: sp.Float(r) for r in expr.atoms(sp.Rational)
                          if not r.is_Integer and r not in exponents and is_decimal(r)})
