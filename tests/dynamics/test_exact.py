"""Exact arithmetic for sympy's exact algorithms: decimals as fractions and back, and the
bounded trigsimp of ctgen.dynamics.lagrange.simplified."""

from __future__ import annotations

import sympy as sp

from ctgen.dynamics import exact, lagrange


def test_a_decimal_is_the_fraction_it_denotes():
    assert exact.fraction(sp.Float(9.81)) == sp.Rational(981, 100)
    assert exact.fraction(sp.Float(-0.4318)) == sp.Rational(-4318, 10000)
    assert exact.fraction(sp.Float(1e-300)) == sp.Rational(1, 10**300)


def test_fractions_and_back_keep_every_double():
    x = sp.Symbol("x")
    expr = sp.Float(9.81) * x + sp.Float(0.1) * x**2 + 3
    fractions, had = exact.with_fractions(expr)
    assert had and not fractions.atoms(sp.Float)
    back = exact.with_decimals(fractions)
    assert back.atoms(sp.Float) == {sp.Float(9.81), sp.Float(0.1)} and back.coeff(x, 0) == 3
    assert exact.with_fractions(x + 1) == (x + 1, False)


def test_trigsimp_cancels_decimals_as_it_does_fractions():
    """0.3 sin^2 + 0.3 cos^2 is 0.3: trigsimp over the fractions finds it."""
    q = sp.Symbol("q")
    assert lagrange.bounded_trigsimp(sp.Float(0.3) * sp.sin(q)**2 + sp.Float(0.3) * sp.cos(q)**2) == sp.Float(0.3)


def test_trigsimp_leaves_an_entry_over_the_bound_expanded(monkeypatch):
    q = sp.Symbol("q")
    entry = (sp.sin(q)**2 + sp.cos(q)**2) * (q + 1)
    assert lagrange.bounded_trigsimp(entry) == q + 1
    monkeypatch.setattr(lagrange, "TRIGSIMP_MAX_OPS", 3)
    monkeypatch.setattr(sp, "trigsimp", lambda e: (_ for _ in ()).throw(AssertionError("trigsimp ran")))
    assert lagrange.bounded_trigsimp(entry) == sp.expand(entry)


def test_back_to_decimals_keeps_the_derivations_own_fractions_and_exponents():
    """1/3 and the 1/2 of a square root are not decimals the spec wrote: they stay exact
    (a Float exponent 0.5 would be lowered to pow(x, 0.5) instead of sqrt)."""
    x, q = sp.symbols("x q")
    expr = sp.Rational(7, 20) * sp.sqrt(x) * sp.cos(q) + sp.sin(q) ** 2 / 3
    back = exact.with_decimals(expr)
    assert back.atoms(sp.Float) == {sp.Float(0.35)}
    assert sp.Rational(1, 3) in back.atoms(sp.Rational) and sp.sqrt(x) in back.atoms(sp.Pow)
    simplified = lagrange.bounded_trigsimp(sp.Float(0.35) * sp.sqrt(x) * sp.cos(q) + sp.sin(q) ** 2 / 3)
    assert sp.sqrt(x) in simplified.atoms(sp.Pow) and sp.Rational(1, 3) in simplified.atoms(sp.Rational)


def test_the_terms_of_an_expansion_are_bounded_before_expanding():
    """expanded_terms counts C(n + k - 1, k - 1) for a power n of k terms, exactly for
    independent symbols, without expanding (sympy's expand of the 64th power of four
    symbols takes 18 s): an entry over the bound is returned as it is."""
    a, b, c, d, q = sp.symbols("a b c d q")
    assert lagrange.expanded_terms((a + b) ** 3) == len(sp.Add.make_args(sp.expand((a + b) ** 3))) == 4
    assert lagrange.expanded_terms((a + b + c) ** 4 * (a + d)) == 15 * 2
    assert lagrange.expanded_terms((a + b + c + d) ** 64) == 47905
    huge = (a + b + c + d) ** 64 * sp.cos(q)
    assert lagrange.bounded_trigsimp(huge) == huge
