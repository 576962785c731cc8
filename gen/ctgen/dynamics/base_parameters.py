"""Dynamics, base parameters: the identifiable combinations of the standard parameters.

Gautier's numerical method (Gautier 1990): stack the regressor Y (:mod:`ctgen.dynamics.regressor`)
over random states into W, whose column space is that of every Y. Its rank, by QR with column
pivoting on W with unit columns, is the number of base parameters. The base columns are
chosen in theta's own order, base to tip and within a body in Pinocchio's order, by QR
without pivoting: column j is kept when it is not a combination of the columns before it.
Each dropped column is then a combination of kept ones, W2 = W1 K, so

    tau = Y theta = Y1 (theta1 + K theta2) = Y_b beta,   Y_b = Y1,   beta = theta1 + K theta2.

In that order a child body's parameters that its joint cannot reveal fold into its
parent's, giving the classical combinations (planar2: ``Izz1 + Ia1 + a1**2*m2``).

K depends on the kinematics only. For small arms (at most EXACT_MAX_JOINTS joints and a
sympy M of at most EXACT_MAX_OPS operations) it is found exactly, in the spec's parameter symbols: the sympy regressor evaluated at points
where every cos q, sin q is rational (t -> ((1 - t^2)/(1 + t^2), 2t/(1 + t^2))), so that the
stacked matrices are exact polynomials in the parameters, then an exact solve on a square
subset of rows, checked on all the other rows. Numbers written as decimals (``gravity =
[0, -9.81, 0]``, a length of 0.4318) enter that solve as the exact fractions they denote
(:mod:`ctgen.dynamics.exact`). The exact solve's work is bounded
before it starts: the stacked matrices must have at most EXACT_MAX_TERMS polynomial terms
in at most EXACT_MAX_SYMBOLS parameter symbols, with coefficients of at most
EXACT_MAX_COEFFICIENT_BITS bits; beyond that, and for larger arms, K is the least-squares
solution in double precision (used to all digits), printed to COEFFICIENT_DIGITS
significant digits.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import sympy as sp
from sympy.polys.matrices import DomainMatrix

from ctgen.dynamics.algebra import CasadiAlgebra, SympyAlgebra
from ctgen.dynamics.chain import Chain
from ctgen.dynamics.exact import with_decimals, with_fractions
from ctgen.dynamics.lagrange import link_inertia
from ctgen.dynamics.regressor import regressor_sx, regressor_sympy, standard_names
from ctgen.dynamics.symbolic import operation_count
from ctgen.spec.expressions import exact_bits

#: A column of the unit-column stack W is independent of the ones before it when its QR
#: diagonal exceeds this: exact dependencies leave rounding, about 1e-15, and parameters
#: that random states excite stand far above 1e-6.
RANK_TOLERANCE = 1e-9
#: Rows of the stack per standard parameter (random states times joints).
ROWS_PER_PARAMETER = 6
#: Seed of the random states (generated code and its header do not change between runs).
SEED = 20240610
#: Arms up to this many joints get exact coefficients (the sympy regressor), when their
#: sympy M has at most EXACT_MAX_OPS operations: a planar 3-joint arm (1000) takes 3 s; a
#: spatial one with tilted axes (35000) would take 20 s for its sympy regressor alone.
EXACT_MAX_JOINTS = 3
EXACT_MAX_OPS = 5000
#: Bounds on the exact solve's input (:func:`_exact_solve_size`), so that its work is bounded
#: whatever the numbers: fraction-free elimination grows with the terms of the entries, the
#: symbols they are polynomials in and the size of their coefficients. Measured here: planar2
#: 0.4 s (122 terms in a1 and g); planar2 with gravity [0, -9.81, 0] 0.4 s (122 terms, 45-bit
#: coefficients); an identified planar2, all numbers, 0.2 s (94 terms, no symbols).
EXACT_MAX_TERMS = 20000
EXACT_MAX_SYMBOLS = 16
EXACT_MAX_COEFFICIENT_BITS = 256
#: Significant digits of double-precision coefficients when printed (their error, a few
#: 1e-14 relative, stays far below the last digit, so the text is the same on every machine).
COEFFICIENT_DIGITS = 10
#: Double-precision coefficients below this (relative to the largest) are zero (rounding).
COEFFICIENT_ZERO = 1e-11


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters of a chain: beta = theta[independent] + K theta[dependent].

    Attributes
    ----------
    standard : tuple of str
        Names of theta's entries (:func:`ctgen.dynamics.regressor.standard_names`).
    independent, dependent : tuple of int
        Indices into theta of the base columns (Y_b = Y[:, independent]) and the others.
    coefficients : sympy.Matrix, shape (len(independent), len(dependent))
        K, exact in the spec's parameter symbols (``exact``) or in numbers.
    exact : bool
    """

    standard: tuple
    independent: tuple
    dependent: tuple
    coefficients: sp.Matrix
    exact: bool

    @property
    def count(self) -> int:
        return len(self.independent)

    @property
    def symbols(self) -> tuple:
        """One sympy symbol per standard parameter (no assumptions: never the same symbol as
        a spec parameter of the same name)."""
        return tuple(sp.Symbol(name) for name in self.standard)

    @property
    def names(self) -> tuple[str, ...]:
        """The base parameters' names: the kept standard parameter's, with ``R`` when others
        are regrouped into it (Khalil's notation)."""
        out = []
        for row, index in enumerate(self.independent):
            regrouped = any(c != 0 for c in self.coefficients.row(row))
            out.append(self.standard[index] + ("R" if regrouped else ""))
        return tuple(out)

    def expressions(self) -> list[sp.Expr]:
        """Each base parameter as a linear combination of the standard symbols."""
        theta = self.symbols
        out = []
        for row, index in enumerate(self.independent):
            terms = [self.coefficients[row, k] * theta[j] for k, j in enumerate(self.dependent)]
            out.append(theta[index] + sp.Add(*terms))
        return out

    def readable(self) -> list[str]:
        """:meth:`expressions` as text: ``Ia1 + Izz1 + a1^2 m2`` (products by a space, powers by ^)."""
        return [readable(e) for e in self.expressions()]

    def unidentifiable(self) -> tuple[str, ...]:
        """Standard parameters with no effect on the torque at all (a zero column of Y)."""
        return tuple(self.standard[j] for k, j in enumerate(self.dependent)
                     if all(c == 0 for c in self.coefficients.col(k)))

    def numeric_coefficients(self, values: dict) -> np.ndarray:
        """K in numbers, the spec's parameter symbols replaced by ``values``."""
        K = self.coefficients.subs(values) if self.exact else self.coefficients
        return np.array(K.evalf(), dtype=float).reshape(self.count, len(self.dependent))

    def projection(self, values: dict) -> np.ndarray:
        """P, shape (count, len(standard)), with beta = P theta."""
        P = np.zeros((self.count, len(self.standard)))
        P[np.arange(self.count), list(self.independent)] = 1.0
        if self.dependent:
            P[:, list(self.dependent)] = self.numeric_coefficients(values)
        return P


def readable(expr: sp.Expr) -> str:
    """A sympy expression as plain text, ``a1^2 m2``: sympy's own text with ``**`` as ^ and
    ``*`` as a space (it writes no other products); double-precision numbers to
    COEFFICIENT_DIGITS significant digits."""
    expr = expr.xreplace({f: sp.Float(float(f"{float(f):.{COEFFICIENT_DIGITS}g}"), COEFFICIENT_DIGITS)
                          for f in expr.atoms(sp.Float)})
    return str(expr).replace("**", "^").replace("*", " ")


def numeric_regressor(chain: Chain, values: dict) -> ca.Function:
    """Y(q, dq, ddq) as a CasADi Function with the spec's numbers (``values``) compiled in."""
    n = chain.nq
    q, dq, ddq = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    algebra = CasadiAlgebra(q, dq, values)
    return ca.Function("Y", [q, dq, ddq], [regressor_sx(chain, algebra, ddq)])


def numeric_base_regressor(chain: Chain, values: dict, base: BaseParameters) -> ca.Function:
    """Y_b(q, dq, ddq), dense, with the spec's numbers (``values``) compiled in."""
    n = chain.nq
    q, dq, ddq = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    Y = regressor_sx(chain, CasadiAlgebra(q, dq, values), ddq)
    Y_b = ca.densify(ca.cse(ca.horzcat(*(Y[:, j] for j in base.independent))))
    return ca.Function("Y_b", [q, dq, ddq], [Y_b])


def random_states(chain: Chain, count: int, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """``count`` states (q, dq, ddq), each shape (count, n): angles uniform over a turn,
    prismatic positions within 1 m, rates and accelerations standard normal."""
    n = chain.nq
    revolute = np.array([j.kind == "revolute" for j in chain.joints])
    q = np.where(revolute, rng.uniform(-np.pi, np.pi, (count, n)), rng.uniform(-1.0, 1.0, (count, n)))
    return q, rng.standard_normal((count, n)), rng.standard_normal((count, n))


def stack(function: ca.Function, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """The regressor (or any (n, k) function of q, dq, ddq) at every row, stacked: (rows n, k)."""
    count = q.shape[0]
    mapped = function.map(count)
    out = np.array(mapped(q.T, dq.T, ddq.T))  # (n, k count): the blocks side by side
    n = q.shape[1]
    return out.reshape(n, count, -1).transpose(1, 0, 2).reshape(count * n, -1)


def _choose_columns(W: np.ndarray) -> tuple[list[int], int]:
    """(base columns in theta's order, rank by pivoted QR) of a stack W."""
    import scipy.linalg  # here, not at the top: 0.2 s that every command would pay through the pipeline

    norms = np.linalg.norm(W, axis=0)
    live = norms > RANK_TOLERANCE * norms.max()
    unit = np.where(live, W / np.where(live, norms, 1.0), 0.0)
    R_pivoted = scipy.linalg.qr(unit, mode="r", pivoting=True)[0]
    diagonal = np.abs(np.diag(R_pivoted))
    rank = int(np.sum(diagonal > RANK_TOLERANCE * max(diagonal[0], 1e-300)))
    R = scipy.linalg.qr(unit, mode="r")[0]
    ordered = [j for j in range(W.shape[1]) if live[j] and abs(R[j, j]) > RANK_TOLERANCE]
    if len(ordered) != rank:  # the sequential test disagrees with the robust count: keep the count's columns
        ordered = sorted(int(j) for j in scipy.linalg.qr(unit, mode="r", pivoting=True)[1][:rank])
    return ordered, rank


def _numeric_coefficients(W: np.ndarray, independent: list, dependent: list) -> sp.Matrix:
    """K by least squares, W2 = W1 K, in double precision: rounding-size entries are zero,
    entries within rounding of a whole number are that integer (a structural +-1), the rest
    kept to all 17 digits (:func:`readable` rounds them for printing)."""
    K, *_ = np.linalg.lstsq(W[:, independent], W[:, dependent], rcond=None)
    scale = max(np.abs(K).max(initial=0.0), 1.0)

    def entry(x):
        if abs(x) < COEFFICIENT_ZERO * scale:
            return sp.Integer(0)
        if abs(x - round(x)) < COEFFICIENT_ZERO * scale:
            return sp.Integer(round(x))
        return sp.Float(repr(float(x)), 17)

    return sp.Matrix([[entry(x) for x in row] for row in K]).reshape(len(independent), len(dependent))


def _rational_point(chain: Chain, algebra: SympyAlgebra, ddq: sp.Matrix, rng) -> dict:
    """A state where every cos q, sin q of a revolute joint is rational, and rates are."""
    def rational():
        return sp.Rational(int(rng.integers(-9, 10)) or 1, int(rng.integers(2, 9)))

    point = {}
    for i, joint in enumerate(chain.joints):
        t = rational()
        if joint.kind == "revolute":
            point[sp.cos(algebra.q[i])] = (1 - t ** 2) / (1 + t ** 2)
            point[sp.sin(algebra.q[i])] = 2 * t / (1 + t ** 2)
        else:
            point[algebra.q[i]] = t
        point[algebra.dq[i]] = rational()
        point[ddq[i]] = rational()
    return point


@dataclass(frozen=True)
class SolveSize:
    """What bounds the work of the exact solve: polynomial terms of all entries, parameter
    symbols they are polynomials in, and the largest coefficient (numerator plus
    denominator bits)."""

    terms: int
    symbols: int
    coefficient_bits: int

    def affordable(self) -> bool:
        return (self.terms <= EXACT_MAX_TERMS and self.symbols <= EXACT_MAX_SYMBOLS
                and self.coefficient_bits <= EXACT_MAX_COEFFICIENT_BITS)


def _exact_solve_size(*matrices: DomainMatrix) -> SolveSize | None:
    """The :class:`SolveSize` of matrices over one domain: the rationals, or polynomials
    over them; None for any other domain (an algebraic number field, expressions), whose
    arithmetic has no such bound."""
    domain = matrices[0].domain
    if domain.is_ZZ or domain.is_QQ:
        def terms_of(element):
            return {(): element}
        ground, symbols = domain, 0
    elif domain.is_PolynomialRing and (domain.domain.is_ZZ or domain.domain.is_QQ):
        def terms_of(element):
            return element
        ground, symbols = domain.domain, len(domain.symbols)
    else:
        return None
    terms, bits = 0, 0
    for matrix in matrices:
        for row in matrix.to_sdm().values():
            for element in row.values():
                coefficients = terms_of(element)
                terms += len(coefficients)
                for coefficient in coefficients.values():
                    bits = max(bits, exact_bits(ground.to_sympy(coefficient)))
    return SolveSize(terms, symbols, bits)


def _exact_coefficients(chain: Chain, values: dict, independent: list, dependent: list, rng) -> sp.Matrix | None:
    """K exactly (module docstring), or None when the exact check fails or the solve would
    be too large (:class:`SolveSize`)."""
    import scipy.linalg  # here, as in _choose_columns

    n = chain.nq
    algebra = SympyAlgebra(n)
    ddq = sp.Matrix(sp.symbols(f"ddq1:{n + 1}", real=True))
    Y = regressor_sympy(chain, algebra, ddq)
    Y, decimals = with_fractions(Y)  # see ctgen.dynamics.exact
    joints = set(algebra.q) | set(algebra.dq) | set(ddq)
    rows = []
    for _ in range(3 * len(independent) // n + 2):
        point = _rational_point(chain, algebra, ddq, rng)
        sample = Y.xreplace({k: v for k, v in point.items() if not k.is_Symbol}).xreplace(point)
        if sample.free_symbols & joints:
            return None  # a joint variable left outside cos/sin: no rational point
        rows.append(sample)
    stacked = sp.Matrix.vstack(*rows)
    Y1, Y2 = stacked[:, independent], stacked[:, dependent]
    numeric = np.array(Y1.subs(values).evalf(), dtype=float)
    square = sorted(scipy.linalg.qr(numeric.T, mode="r", pivoting=True)[1][:len(independent)])
    # fraction-free over the polynomials in the parameters (A X = den B): sympy's LUsolve on
    # plain expressions, or LU over the rational functions with a gcd at every step, takes
    # minutes for a 3-joint arm where this takes a second
    A = DomainMatrix.from_Matrix(Y1[square, :])
    B = DomainMatrix.from_Matrix(Y2[square, :]).convert_to(A.domain)
    size = _exact_solve_size(A, B)
    if size is None or not size.affordable():
        return None
    X, den = A.solve_den(B)
    K = (X.to_Matrix() / A.domain.to_sympy(den)).applyfunc(lambda e: sp.factor(sp.cancel(e)))
    residual = (Y1 * K - Y2).applyfunc(sp.cancel)
    if not residual.is_zero_matrix:
        return None
    return with_decimals(K) if decimals else K


def _small(chain: Chain) -> bool:
    """Whether the exact route is affordable (EXACT_MAX_JOINTS, EXACT_MAX_OPS); the size of
    the sympy M (0.4 s for a spatial 3-joint arm) tells, as in ctgen.dynamics.symbolic."""
    if chain.nq > EXACT_MAX_JOINTS:
        return False
    return operation_count(link_inertia(chain, SympyAlgebra(chain.nq))[1]) <= EXACT_MAX_OPS


def base_parameters(chain: Chain, values: dict, exact: bool | None = None) -> BaseParameters:
    """The base parameters of ``chain`` (module docstring).

    Parameters
    ----------
    chain : Chain
    values : dict
        The spec's parameter symbols with their nominal numbers (the kinematics at which
        the rank and the choice of columns are decided).
    exact : bool, optional
        Exact coefficients; by default for the small arms of :func:`_small`.
    """
    rng = np.random.default_rng(SEED)
    names = standard_names(chain.nq)
    count = -(-ROWS_PER_PARAMETER * len(names) // chain.nq)
    W = stack(numeric_regressor(chain, values), *random_states(chain, count, rng))
    independent, _ = _choose_columns(W)
    dependent = [j for j in range(len(names)) if j not in independent]
    K = None
    if (_small(chain) if exact is None else exact) and dependent:
        K = _exact_coefficients(chain, values, independent, dependent, rng)
    if K is None:
        K = _numeric_coefficients(W, independent, dependent) if dependent else sp.zeros(len(independent), 0)
        return BaseParameters(names, tuple(independent), tuple(dependent), K, False)
    return BaseParameters(names, tuple(independent), tuple(dependent), K, True)
