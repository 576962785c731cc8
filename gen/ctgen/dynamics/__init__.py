"""Dynamics stage: a spec's rigid-body dynamics as symbolic expressions.

The chain model (``chain``), the derivation's arithmetic in sympy or CasADi SX
(``algebra``, ``lower``), Lagrange's equations (``lagrange``), the recursive Newton-Euler
algorithm (``newton_euler``), explicit models (``explicit``), model-error scales
(``model_error``), and ``symbolic``, the one place that decides sympy or SX and derives a
spec once; ``display`` formats the result for ``ctgen derive``.
"""
