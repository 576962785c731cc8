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
