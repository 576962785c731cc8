"""Dynamics, algebra: the arithmetic the derivations run on, as interchangeable strategies.

The Lagrange derivation (:mod:`ctgen.dynamics.lagrange`), recursive Newton-Euler
(:mod:`ctgen.dynamics.newton_euler`) and the Christoffel symbols of explicit models are
written once against this small interface (``zeros``, ``eye``, ``sign``, ``constant``,
``motion``, ``cross``, ``dot``, ``diff``, ``scalar``, ``column``, ``matrix``, ``@`` and the joint
variables ``q``, ``dq``) and run in sympy, where results are exact and printable, or in CasADi SX,
where nothing is expanded and 7-joint arms derive in seconds.
"""

from __future__ import annotations

import casadi as ca
import sympy as sp

from ctgen.dynamics.chain import joint_motion
from ctgen.dynamics.lower import Lowering
from ctgen.spec.types import joint_symbols

_ANGLE = sp.Symbol("_joint_variable", real=True)


class SympyAlgebra:
    """The derivation's arithmetic in sympy: exact, readable, printable; for small arms."""

    zeros = staticmethod(sp.zeros)
    eye = staticmethod(sp.eye)
    sign = staticmethod(sp.sign)
    #: No measure of evaluation cost: choices made by size (the CRBA's meeting frames)
    #: keep their classical default in sympy, where results are exact anyway.
    instructions = None

    def __init__(self, n: int, symbols: tuple | None = None):
        """Joint symbols q, dq: ``symbols`` if given, else q1..qn, dq1..dqn."""
        self.q, self.dq = symbols if symbols is not None else joint_symbols(n)

    @staticmethod
    def constant(value):
        """A constant of the chain (numbers and parameter symbols) as an element."""
        return value

    @staticmethod
    def motion(joint, q):
        return joint_motion(joint, q)

    @staticmethod
    def cross(a, b):
        return a.cross(b)

    @staticmethod
    def diff(matrix, x):
        return matrix.diff(x)

    @staticmethod
    def scalar(matrix_1x1):
        return matrix_1x1[0, 0]

    @staticmethod
    def dot(a, b):
        return a.dot(b)

    @staticmethod
    def column(entries):
        return sp.Matrix(entries)

    @staticmethod
    def matrix(rows):
        return sp.Matrix(rows)


class CasadiAlgebra:
    """The same arithmetic in CasADi SX: no expansion, shared graph, AD for derivatives.

    It scales to 6-7 joints where sympy's expression trees blow up; the sympy and SX
    derivations are checked against each other on small arms.

    Parameters
    ----------
    q, dq : casadi.SX, shape (n, 1)
    bindings : dict
        Each parameter symbol as an SX expression or a number, for lowering constants.
    """

    zeros = staticmethod(ca.SX.zeros)
    eye = staticmethod(ca.SX.eye)
    sign = staticmethod(ca.sign)

    def __init__(self, q, dq, bindings: dict):
        self.q, self.dq = q, dq
        self._bindings = dict(bindings)
        self._constants = Lowering(self._bindings)

    def constant(self, value):
        if isinstance(value, sp.MatrixBase):
            return self._constants.matrix(value)
        return self._constants(sp.sympify(value))

    def motion(self, joint, q):
        # the motion's cos/sin written once in sympy with a stand-in angle, lowered with
        # the angle bound to this joint's SX variable
        return Lowering({**self._bindings, _ANGLE: q}).matrix(joint_motion(joint, _ANGLE))

    @staticmethod
    def cross(a, b):
        return ca.cross(a, b)

    @staticmethod
    def instructions(expr) -> int:
        """SX instructions of ``expr`` as a header counts them (common subexpressions
        shared, as :func:`ctgen.codegen.ports.make_function` does)."""
        return ca.Function("size", ca.symvar(expr), ca.cse([ca.densify(expr)])).n_instructions()

    @staticmethod
    def diff(matrix, x):
        rows, cols = matrix.shape
        return ca.reshape(ca.jacobian(ca.vec(matrix), x), rows, cols)

    @staticmethod
    def scalar(matrix_1x1):
        return matrix_1x1

    @staticmethod
    def dot(a, b):
        return ca.dot(a, b)

    @staticmethod
    def column(entries):
        return ca.vertcat(*entries)

    @staticmethod
    def matrix(rows):
        return ca.vertcat(*(ca.horzcat(*row) for row in rows))
