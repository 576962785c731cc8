"""Robustness, interval: enclosures of a CasADi SX Function over boxes, by interval arithmetic
and by second-order Taylor models.

A :class:`Program` is the SX algorithm of a ``casadi.Function`` read once, instruction by
instruction (``n_instructions``, ``instruction_id``, ``instruction_input``,
``instruction_output``, ``instruction_constant``); :func:`enclose` runs it on intervals
[lower, upper] instead of numbers, vectorised over any number B of boxes at once: each work
register is one numpy array of shape (2, B), row 0 the lower ends and row 1 the upper ends,
so that one numpy call treats both ends of every box. Every result of an operation is
rounded outwards (:func:`widen`), so that the computed interval contains the exact real
result of the operation on every point of its operands' intervals:

- ``+ - * /`` and ``sqrt`` are correctly rounded in IEEE 754 double, so one ulp outwards
  covers their rounding;
- ``sin, cos, exp, log`` are numpy's, tested to 1 ulp in double by numpy's own validation
  sets (``numpy/_core/tests/data/umath-validation-set-*.csv``); their results are widened
  by 1 + TRANSCENDENTAL_ULPS ulps;
- negation, doubling, ``fabs``, ``fmin``, ``fmax`` and comparisons of ends are exact.

By induction over the instructions each output interval contains the Function's exact value
at every point of the input box (the fundamental theorem of interval arithmetic). The
enclosure is not tight: every occurrence of a variable is treated as independent (the
dependency problem), so it shrinks with the box only linearly and loses every cancellation.
:func:`enclose_models` runs the same program on second-order Taylor models (the section
below): polynomials of degree 2 in the box's normalised coordinates with a rigorous bound on
the rest, exact to second order, whose overestimate is of third order; ctgen.robustness.
certificate encloses the linearised loop with them. Unbounded and unknown values:
a division by an interval that may hold 0 gives [-inf, inf]; NaN (inf - inf, 0 * inf) means
"any value" and propagates, or becomes the whole range of a bounded function (sin, cos); the
caller treats a non-finite end as no bound. An instruction whose operation is not in
OPERATIONS raises, naming it: a graph is enclosed entirely or not at all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

#: Ulps by which the results of numpy's sin, cos, exp and log are widened beyond the one of
#: every rounded operation (numpy validates them to 1 ulp in double).
TRANSCENDENTAL_ULPS = 4
#: Relative slack with which an interval is taken to contain an extremum of sin or cos
#: (x = pi/2 + k pi, located with a rounded pi): taking one it does not hold is conservative.
EXTREMUM_SLACK = 1e-12
#: One ulp of a number y is at most |y| ULP; TINY (2^-1074) is the spacing at 0 and below
#: the normal range.
ULP = 2.0 ** -52
TINY = 2.0 ** -1074
_INF = np.inf
#: Row 0 of a register moves down, row 1 up; the steps of :func:`widen` for one ulp and for
#: a transcendental function's.
_OUTWARD = np.array([[-1.0], [1.0]])
_STEPS = {k: (_OUTWARD * (k * ULP), _OUTWARD * (k * TINY)) for k in (1, 1 + TRANSCENDENTAL_ULPS)}


def widen(x: np.ndarray, ulps: int = 1) -> np.ndarray:
    """[lower, upper] (2, B) moved outwards by at least ``ulps`` ulps at each end (a new array).

    lower + (-(ulps 2^-52 |lower| + ulps 2^-1074)) in round-to-nearest: the amount added is at
    least ``ulps`` ulps of the lower end (2^-52 |y| is exact, or at least 2^-1074, for every
    y), so the sum is at or below the representable number that many ulps below it, and
    rounding is monotone; likewise upwards. Four numpy calls for both ends, in place (numpy.
    nextafter costs three times as much). NaN stays NaN; a lower end at +inf or an upper one at
    -inf becomes NaN (unknown), which is conservative.
    """
    relative, absolute = _STEPS[ulps] if ulps in _STEPS else (_OUTWARD * (ulps * ULP), _OUTWARD * (ulps * TINY))
    out = np.abs(x)
    out *= relative
    out += absolute
    out += x
    return out


def down(y) -> np.ndarray:
    """A number at or below y less one ulp, for each y (as :func:`widen`'s lower row)."""
    y = np.asarray(y, float)
    return y - ULP * np.abs(y) - TINY


def up(y) -> np.ndarray:
    """A number at or above y plus one ulp, for each y (as :func:`widen`'s upper row)."""
    y = np.asarray(y, float)
    return y + ULP * np.abs(y) + TINY


def magnitude(lower, upper) -> np.ndarray:
    """max |x| over [lower, upper], elementwise."""
    return np.maximum(np.abs(lower), np.abs(upper))


def pair(lower, upper) -> np.ndarray:
    """The register (2, B) of the intervals [lower, upper]."""
    return np.stack([np.asarray(lower, float), np.asarray(upper, float)])


# -- the operations: each takes registers (2, B) and returns a new one ---------------------------


def add(a, b):
    """[a] + [b]."""
    return widen(a + b)


def sub(a, b):
    """[a] - [b]: [a_lo - b_hi, a_hi - b_lo]."""
    return widen(a - b[::-1])


def _hull(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The register [min, max] (2, B) of four values, given as two (2, B) arrays: low holds
    (a_lo b_lo, a_lo b_hi) and high (a_hi b_lo, a_hi b_hi), or the quotients; NaN if any is."""
    smaller, larger = np.minimum(low, high), np.maximum(low, high)
    out = np.empty_like(low)
    np.minimum(smaller[0], smaller[1], out=out[0])
    np.maximum(larger[0], larger[1], out=out[1])
    return out


def mul(a, b):
    """[a] * [b]: the hull of the four products of the ends (0 * inf is NaN: unknown)."""
    return widen(_hull(a[0] * b, a[1] * b))


def div(a, b):
    """[a] / [b]: the hull of the four quotients, or [-inf, inf] where [b] may hold 0."""
    safe = (b[0] > 0) | (b[1] < 0)
    if safe.all():
        return widen(_hull(a[0] / b, a[1] / b))
    b = np.where(safe, b, 1.0)
    return np.where(safe, widen(_hull(a[0] / b, a[1] / b)), _OUTWARD * _INF)


def neg(a):
    """-[a] (exact)."""
    return -a[::-1]


def twice(a):
    """2 [a] (exact)."""
    return 2 * a


def sq(a):
    """[a]^2: [0, max] where [a] holds 0."""
    squares = a * a
    lower = np.where(a[0] >= 0, squares[0], np.where(a[1] <= 0, squares[1], 0.0))
    out = widen(np.stack([lower, squares.max(axis=0)]))
    out[0] = np.maximum(out[0], 0.0)
    return out


def sqrt(a):
    """sqrt of [a] clipped to [0, inf): the real values the operand may take."""
    out = widen(np.sqrt(np.maximum(a, 0.0)))
    out[0] = np.maximum(out[0], 0.0)
    return out


def inv(a):
    """1 / [a]."""
    return div(np.ones_like(a), a)


def fabs(a):
    """|[a]| (exact)."""
    lower = np.where(a[0] >= 0, a[0], np.where(a[1] <= 0, -a[1], 0.0))
    return np.stack([lower, np.abs(a).max(axis=0)])


def exp(a):
    """exp([a]), increasing."""
    out = widen(np.exp(a), 1 + TRANSCENDENTAL_ULPS)
    out[0] = np.maximum(out[0], 0.0)
    return out


def log(a):
    """log([a]), increasing: -inf at a lower end <= 0, unknown (NaN) where [a] is wholly negative."""
    out = widen(np.log(a), 1 + TRANSCENDENTAL_ULPS)
    out[0] = np.where(a[0] > 0, out[0], -_INF)
    return out


def fmin(a, b):
    """min([a], [b]) (exact)."""
    return np.minimum(a, b)


def fmax(a, b):
    """max([a], [b]) (exact)."""
    return np.maximum(a, b)


def _may_hold(a: np.ndarray, phase: float) -> np.ndarray:
    """Whether [a] may hold a point phase + 2 k pi (with slack: yes when unsure), (B,)."""
    slack = EXTREMUM_SLACK * (1.0 + np.abs(a).max(axis=0))
    first = np.ceil((a[0] - slack - phase) / (2 * math.pi))
    return first * (2 * math.pi) + phase <= a[1] + slack


def _periodic(a, function, maximum_at: float, minimum_at: float):
    """A 2 pi periodic function with one maximum 1 (at maximum_at) and one minimum -1 per period."""
    values = function(a)
    out = widen(np.stack([values.min(axis=0), values.max(axis=0)]), 1 + TRANSCENDENTAL_ULPS)
    whole = ~(a[1] - a[0] < 2 * math.pi)  # also where an end is not finite (NaN)
    out[1] = np.where(whole | _may_hold(a, maximum_at), 1.0, np.minimum(out[1], 1.0))
    out[0] = np.where(whole | _may_hold(a, minimum_at), -1.0, np.maximum(out[0], -1.0))
    return out


def sin(a):
    """sin([a]): the ends' values, and 1 or -1 where [a] may hold pi/2 or -pi/2 (+ 2 k pi)."""
    return _periodic(a, np.sin, math.pi / 2, -math.pi / 2)


def cos(a):
    """cos([a]): the ends' values, and 1 or -1 where [a] may hold 0 or pi (+ 2 k pi)."""
    return _periodic(a, np.cos, 0.0, math.pi)


def assign(a):
    """The operand itself."""
    return a


#: casadi operation code -> (arity, interval function).
OPERATIONS = {
    ca.OP_ADD: (2, add), ca.OP_SUB: (2, sub), ca.OP_MUL: (2, mul), ca.OP_DIV: (2, div),
    ca.OP_FMIN: (2, fmin), ca.OP_FMAX: (2, fmax),
    ca.OP_NEG: (1, neg), ca.OP_TWICE: (1, twice), ca.OP_SQ: (1, sq), ca.OP_SQRT: (1, sqrt),
    ca.OP_INV: (1, inv), ca.OP_FABS: (1, fabs), ca.OP_EXP: (1, exp), ca.OP_LOG: (1, log),
    ca.OP_SIN: (1, sin), ca.OP_COS: (1, cos), ca.OP_ASSIGN: (1, assign),
}


def operation_name(code: int) -> str:
    """``OP_<NAME>`` of a casadi operation code (for messages)."""
    return next((name for name in dir(ca) if name.startswith("OP_") and getattr(ca, name) == code), f"operation {code}")


@dataclass(frozen=True)
class Program:
    """The SX algorithm of a Function as a list of instructions.

    Attributes
    ----------
    name : str
    instructions : tuple of (int, tuple, tuple, float)
        (operation code, input indices, output indices, constant) per instruction, as casadi
        gives them: for OP_INPUT the input is (input, nonzero) and the output (register,);
        for OP_OUTPUT the input is (register,) and the output (output, nonzero).
    registers : int
        Work registers (``sz_w``).
    input_sizes, output_sizes : tuple of int
        Nonzeros of each input and output.
    """

    name: str
    instructions: tuple
    registers: int
    input_sizes: tuple
    output_sizes: tuple

    @staticmethod
    def of(function: ca.Function) -> Program:
        """Read ``function``'s algorithm.

        Raises
        ------
        TypeError
            If ``function`` is not an SX Function (no instruction list).
        ValueError
            Naming the first operation the interval arithmetic does not have.
        """
        if not function.is_a("SXFunction"):
            raise TypeError(f"{function.name()}: interval enclosure needs an SX Function, not {function.class_name()}")
        instructions = []
        for k in range(function.n_instructions()):
            code = function.instruction_id(k)
            if code not in OPERATIONS and code not in (ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT):
                raise ValueError(f"{function.name()}: instruction {k} is {operation_name(code)}, which the interval "
                                 "arithmetic does not enclose")
            constant = function.instruction_constant(k) if code == ca.OP_CONST else 0.0
            instructions.append((code, tuple(function.instruction_input(k)), tuple(function.instruction_output(k)),
                                 constant))
        return Program(function.name(), tuple(instructions), function.sz_w(),
                       tuple(function.nnz_in(i) for i in range(function.n_in())),
                       tuple(function.nnz_out(i) for i in range(function.n_out())))


def _checked(program: Program, lower: list, upper: list) -> tuple[list, list, int]:
    lower = [np.asarray(x, float) for x in lower]
    upper = [np.asarray(x, float) for x in upper]
    if len(lower) != len(program.input_sizes) or len(upper) != len(lower):
        raise ValueError(f"{program.name}: expected {len(program.input_sizes)} inputs")
    count = lower[0].shape[0] if lower else 1
    for i, (lo, hi) in enumerate(zip(lower, upper)):
        if lo.shape != (count, program.input_sizes[i]) or hi.shape != lo.shape:
            raise ValueError(f"{program.name}: input {i} must have shape ({count}, {program.input_sizes[i]})")
        if np.any(~(lo <= hi)):
            raise ValueError(f"{program.name}: input {i} has a lower bound above its upper bound (or a NaN)")
    return lower, upper, count


def enclose(program: Program, lower: list, upper: list) -> tuple[list, list]:
    """Enclosures of every output over B boxes.

    Parameters
    ----------
    program : Program
    lower, upper : list of array_like, one per input, each shape (B, nnz_in)
        The boxes: input i's nonzeros (column-major, as casadi stores them) lie in
        [lower[i], upper[i]] (elementwise lower <= upper; a point is lower == upper).

    Returns
    -------
    lower, upper : list of numpy.ndarray, one per output, each shape (B, nnz_out)
        Each output nonzero's exact value at every point of each box lies between them (an
        end that is not finite, or NaN, bounds nothing).
    """
    lower, upper, count = _checked(program, lower, upper)
    registers = [None] * program.registers
    outputs = [np.zeros((2, count, size)) for size in program.output_sizes]
    # inputs as (nonzero, 2, B): each instruction then reads one contiguous register
    columns = [np.ascontiguousarray(np.stack([lo.T, hi.T], axis=1)) for lo, hi in zip(lower, upper)]
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):  # NaN: unknown; inf: unbounded
        for code, args, res, constant in program.instructions:
            if code == ca.OP_CONST:
                registers[res[0]] = np.full((2, count), constant)
            elif code == ca.OP_INPUT:
                registers[res[0]] = columns[args[0]][args[1]]
            elif code == ca.OP_OUTPUT:
                outputs[res[0]][:, :, res[1]] = registers[args[0]]
            else:
                arity, operation = OPERATIONS[code]
                registers[res[0]] = operation(registers[args[0]], registers[args[1]]) if arity == 2 else \
                    operation(registers[args[0]])
    return [out[0] for out in outputs], [out[1] for out in outputs]


# -- second-order Taylor models ---------------------------------------------------------------------
#
# A model over m symbols eps in [-1, 1]^m is a register (K, B), K = 1 + m + m (m + 1) / 2 + 1:
# row 0 the centre c, rows 1..m the linear coefficients a_i, then the quadratic ones a_ij (i <= j,
# in Layout.pairs order), and last a bound e >= 0. It stands for every function x(eps) with
#
#     |x(eps) - (c + sum_i a_i eps_i + sum_{i <= j} a_ij eps_i eps_j)| <= e   on the whole box.
#
# Operations keep the polynomial part of degree 2 exact, so the dependency problem appears only
# at third order (x - x is 0 +- rounding; a product keeps its signed quadratic terms), and put
# what is of higher degree, and every rounding of the computed coefficients, into e.


#: Relative allowance for the rounding of a bound computed from nonnegative terms (up to 30
#: roundings of relative 2^-53 each), and its absolute companion below the normal range.
ERROR_ROUNDING = 16 * ULP
ERROR_TINY = 1024 * TINY
#: Roundings allowed per computed coefficient, in ULP (2^-52) of the sum of the magnitudes of
#: its terms (a quadratic coefficient of a product has 4 products and 3 sums: 7 of 2^-53).
COEFFICIENT_ROUNDING = 4 * ULP


class Layout:
    """Where each coefficient of a model over ``symbols`` symbols lives in its register (made
    once per m by :func:`layout_of`; read-only).

    Attributes
    ----------
    symbols : int
        m.
    pairs : tuple of (int, int)
        The quadratic terms (i, j), i <= j, in row order after the linear ones.
    rows : int
        K = 2 + m + m (m + 1) / 2.
    linear, quadratic : slice
        Rows of the a_i and of the a_ij.
    squares, crosses : numpy.ndarray of int
        Rows of the a_ii and of the a_ij with i < j.
    first, second : numpy.ndarray of int
        Per pair, i and j (indices into the linear coefficients).
    """

    def __init__(self, symbols: int):
        self.symbols = symbols
        self.pairs = tuple((i, j) for i in range(symbols) for j in range(i, symbols))
        self.rows = 2 + symbols + len(self.pairs)
        self.linear = slice(1, 1 + symbols)
        self.quadratic = slice(1 + symbols, self.rows - 1)
        self.squares = np.array([1 + symbols + k for k, (i, j) in enumerate(self.pairs) if i == j], dtype=int)
        self.crosses = np.array([1 + symbols + k for k, (i, j) in enumerate(self.pairs) if i != j], dtype=int)
        self.first = np.array([i for i, _ in self.pairs], dtype=int)
        self.second = np.array([j for _, j in self.pairs], dtype=int)
        self.mixed = (self.first != self.second)[:, None]

    def __repr__(self) -> str:
        return f"Layout({self.symbols})"


@lru_cache(maxsize=None)
def layout(symbols: int) -> Layout:
    """The layout of models over ``symbols`` symbols."""
    return Layout(symbols)


@lru_cache(maxsize=None)
def layout_of(rows: int) -> Layout:
    """The layout whose registers have ``rows`` rows.

    Raises
    ------
    ValueError
        If no number of symbols gives ``rows``.
    """
    m = 0
    while 2 + m + m * (m + 1) // 2 < rows:
        m += 1
    if 2 + m + m * (m + 1) // 2 != rows:
        raise ValueError(f"{rows} rows is no Taylor model's register")
    return layout(m)


def _bound(value: np.ndarray) -> np.ndarray:
    """``value`` (a sum of nonnegative terms, rounded to nearest) raised to bound the exact sum."""
    return value * (1 + ERROR_ROUNDING) + ERROR_TINY


def _sizes(x: np.ndarray, layout: Layout) -> tuple[np.ndarray, np.ndarray]:
    """(L, Q): bounds on |linear part| and |quadratic part| over the box, (B,) each."""
    return np.abs(x[layout.linear]).sum(axis=0), np.abs(x[layout.quadratic]).sum(axis=0)


def model_range(x: np.ndarray) -> np.ndarray:
    """The interval register (2, B) that holds every value of the model x (K, B), rounded
    outwards (eps_i^2 in [0, 1] for the squares, |eps_i eps_j| <= 1 for the others)."""
    layout = layout_of(len(x))
    squares = x[layout.squares]
    spread = np.abs(x[layout.linear]).sum(axis=0) + np.abs(x[layout.crosses]).sum(axis=0) + x[-1]
    low = _bound(spread + np.maximum(-squares, 0.0).sum(axis=0))
    high = _bound(spread + np.maximum(squares, 0.0).sum(axis=0))
    return widen(np.stack([x[0] - low, x[0] + high]))


def _with_error(x: np.ndarray, error: np.ndarray) -> np.ndarray:
    """x (a new register) with its error row set to the bound of ``error``."""
    x[-1] = _bound(error)
    return x


def constant_model(register: np.ndarray, layout: Layout) -> np.ndarray:
    """The model of an interval register (2, B) with no polynomial part: its midpoint, and its
    half-width as error."""
    out = np.zeros((layout.rows, register.shape[1]))
    out[0] = (register[0] + register[1]) / 2
    return _with_error(out, np.maximum(register[1] - out[0], out[0] - register[0]) * (1 + ULP))


def model_add(x, y):
    """x + y: the coefficients add (one rounding each), so do the bounds."""
    z = x + y
    return _with_error(z, x[-1] + y[-1] + ULP * np.abs(z[:-1]).sum(axis=0))


def model_sub(x, y):
    """x - y."""
    z = x - y
    return _with_error(z, x[-1] + y[-1] + ULP * np.abs(z[:-1]).sum(axis=0))


def model_neg(x):
    """-x (exact)."""
    z = -x
    z[-1] = x[-1]
    return z


def model_twice(x):
    """2 x (exact)."""
    return 2 * x


def model_assign(x):
    """x itself."""
    return x


def _outer(x: np.ndarray, y: np.ndarray, layout: Layout) -> np.ndarray:
    """The quadratic coefficients of (sum a_i eps_i)(sum b_j eps_j), in pairs order: a_i b_i for
    a square, a_i b_j + a_j b_i otherwise."""
    a, b = x[layout.linear], y[layout.linear]
    return a[layout.first] * b[layout.second] + layout.mixed * (a[layout.second] * b[layout.first])


def model_mul(x, y):
    """x y = (x0 + lx + qx + rx)(y0 + ly + qy + ry), rx and ry the remainders: the polynomial
    part to degree 2 is x0 y0 + (x0 ly + y0 lx) + (x0 qy + y0 qx + lx ly); the rest is bounded by
    Lx Qy + Qx Ly + Qx Qy + (|x0| + Lx + Qx) ey + (|y0| + Ly + Qy) ex + ex ey, and the roundings
    by COEFFICIENT_ROUNDING times the terms' magnitudes."""
    layout = layout_of(len(x))
    m = layout.symbols
    x0, y0, ex, ey = x[0], y[0], x[-1], y[-1]
    z = x0 * y
    z += y0 * x  # the linear and quadratic rows; the centre and the bound are set below
    z[0] = x0 * y0
    a, b = x[layout.linear], y[layout.linear]
    outer = a[layout.first] * b[layout.second]
    if layout.crosses.size:
        outer += layout.mixed * (a[layout.second] * b[layout.first])
    z[layout.quadratic] += outer
    magnitude_x, magnitude_y = np.abs(x[1:-1]), np.abs(y[1:-1])
    Lx, Qx = magnitude_x[:m].sum(axis=0), magnitude_x[m:].sum(axis=0)
    Ly, Qy = magnitude_y[:m].sum(axis=0), magnitude_y[m:].sum(axis=0)
    ax, ay = np.abs(x0), np.abs(y0)
    sx, sy = Lx + Qx, Ly + Qy
    rounding = np.abs(z[0]) + ax * sy + ay * sx + Lx * Ly
    error = Lx * Qy + Qx * Ly + Qx * Qy + (ax + sx) * ey + (ay + sy) * ex + ex * ey
    z[-1] = (error + COEFFICIENT_ROUNDING * rounding) * (1 + ERROR_ROUNDING) + ERROR_TINY
    return z


def model_sq(x):
    """x^2, as x x."""
    return model_mul(x, x)


def _composed(x, f0, f1, f2, third, exact: int):
    """f(x) = f0 + f1 d + f2 d^2 / 2 + R with d = x - x0 and |R| <= third |d|^3 / 6, ``third`` (B,)
    a bound on |f'''| over the range; f0, f1, f2 (B,) as computed, each within ``exact`` ulps
    of the true value at x0."""
    layout = layout_of(len(x))
    d = x.copy()
    d[0] = 0.0
    d2 = model_mul(d, d)
    L, Q = _sizes(d, layout)
    size = _bound(L + Q + d[-1])  # a bound on |d| over the box
    z = f1 * d + (f2 / 2) * d2
    z[0] = f0
    slack = exact * ULP
    rounding = (COEFFICIENT_ROUNDING * (np.abs(f1) * (L + Q) + np.abs(f2) / 2 * _sizes(d2, layout)[1])
                + slack * (np.abs(f0) + np.abs(f1) * size + np.abs(f2) * size * size / 2) + exact * TINY)
    error = np.abs(f1) * d[-1] + np.abs(f2) / 2 * d2[-1] + third * size * size * size / 6
    return _with_error(z, error * (1 + slack) + rounding)


def _away_from_zero(x) -> tuple[np.ndarray, np.ndarray]:
    """(a lower bound of |x| over the model's range, 0 where it may hold 0; the sign) (B,)."""
    r = model_range(x)
    return np.where(r[0] > 0, r[0], np.where(r[1] < 0, -r[1], 0.0)), np.where(r[0] > 0, 1.0, -1.0)


def model_inv(y):
    """1 / y: f = 1/y0, -1/y0^2, 2/y0^3, |f'''| <= 6 / min |y|^4; unknown (NaN) where the range
    may hold 0."""
    low, _ = _away_from_zero(y)
    safe = low > 0
    f0 = 1 / np.where(safe, y[0], 1.0)
    f1 = -f0 * f0
    low = np.where(safe, low, 1.0)
    fourth = down(down(low * low) * down(low * low))
    out = _composed(y, f0, f1, -2 * f1 * f0, 6 / fourth, 8)
    return out if safe.all() else np.where(safe, out, np.nan)


def model_div(x, y):
    """x / y = x (1 / y)."""
    return model_mul(x, model_inv(y))


def model_sqrt(x):
    """sqrt(x): f = s, 1/(2 s), -1/(4 s^3) (s = sqrt(x0)), |f'''| <= 3 / (8 min^(5/2)) where the
    range is positive; else the interval [0, sqrt(max)] with no polynomial part."""
    low, sign = _away_from_zero(x)
    safe = (low > 0) & (sign > 0)
    s0 = np.sqrt(np.where(safe, x[0], 1.0))
    low = np.where(safe, low, 1.0)
    f1 = 1 / (2 * s0)
    power = down(down(low * low) * down(np.sqrt(low)))
    out = _composed(x, s0, f1, -f1 / (2 * s0 * s0), 3 / (8 * power), 8)
    return out if safe.all() else np.where(safe, out, constant_model(sqrt(model_range(x)), layout_of(len(x))))


def _bounded(x, out, function):
    """The model ``out`` of sin or cos, or the interval enclosure (no polynomial part) where
    the model's remainder alone is wider than that (a wide argument: the polynomial part
    carries the correlations, so it is kept wherever it is of use)."""
    whole = constant_model(function(model_range(x)), layout_of(len(x)))
    return np.where(out[-1] > whole[-1], whole, out)


def model_sin(x):
    """sin(x): f = sin, cos, -sin at x0, |f'''| <= 1."""
    s, c = np.sin(x[0]), np.cos(x[0])
    return _bounded(x, _composed(x, s, c, -s, 1.0, 1 + TRANSCENDENTAL_ULPS), sin)


def model_cos(x):
    """cos(x): f = cos, -sin, -cos at x0, |f'''| <= 1."""
    s, c = np.sin(x[0]), np.cos(x[0])
    return _bounded(x, _composed(x, c, -s, -c, 1.0, 1 + TRANSCENDENTAL_ULPS), cos)


def model_exp(x):
    """exp(x): f = f' = f'' = exp(x0), |f'''| <= exp(max of the range)."""
    value = np.exp(x[0])
    return _composed(x, value, value, value, exp(model_range(x))[1], 1 + TRANSCENDENTAL_ULPS)


def model_log(x):
    """log(x): f = log x0, 1/x0, -1/x0^2, |f'''| <= 2 / min^3, where the range is positive; else
    unknown (NaN)."""
    low, sign = _away_from_zero(x)
    safe = (low > 0) & (sign > 0)
    x0 = np.where(safe, x[0], 1.0)
    low = np.where(safe, low, 1.0)
    f1 = 1 / x0
    out = _composed(x, np.log(x0), f1, -f1 * f1, 2 / down(down(low * low) * low), 1 + TRANSCENDENTAL_ULPS)
    return out if safe.all() else np.where(safe, out, np.nan)


def _which(rx, ry, smaller: bool) -> np.ndarray:
    """1 where x is the min (``smaller``) or the max on the whole box, 2 where y is, else 0."""
    x_first = rx[1] <= ry[0] if smaller else rx[0] >= ry[1]
    y_first = ry[1] <= rx[0] if smaller else ry[0] >= rx[1]
    return np.where(x_first, 1, np.where(y_first, 2, 0))


def model_fmin(x, y):
    """min(x, y): x or y where one is below the other on the whole box, else the interval hull."""
    rx, ry = model_range(x), model_range(y)
    pick = _which(rx, ry, True)
    return np.where(pick == 1, x, np.where(pick == 2, y, constant_model(fmin(rx, ry), layout_of(len(x)))))


def model_fmax(x, y):
    """max(x, y)."""
    rx, ry = model_range(x), model_range(y)
    pick = _which(rx, ry, False)
    return np.where(pick == 1, x, np.where(pick == 2, y, constant_model(fmax(rx, ry), layout_of(len(x)))))


def model_fabs(x):
    """|x|: x or -x where the range has one sign, else the interval [0, max |x|]."""
    r = model_range(x)
    return np.where(r[0] >= 0, x, np.where(r[1] <= 0, model_neg(x), constant_model(fabs(r), layout_of(len(x)))))


#: casadi operation code -> (arity, Taylor model function).
MODEL_OPERATIONS = {
    ca.OP_ADD: (2, model_add), ca.OP_SUB: (2, model_sub), ca.OP_MUL: (2, model_mul),
    ca.OP_DIV: (2, model_div), ca.OP_FMIN: (2, model_fmin), ca.OP_FMAX: (2, model_fmax),
    ca.OP_NEG: (1, model_neg), ca.OP_TWICE: (1, model_twice), ca.OP_SQ: (1, model_sq),
    ca.OP_SQRT: (1, model_sqrt), ca.OP_INV: (1, model_inv), ca.OP_FABS: (1, model_fabs),
    ca.OP_EXP: (1, model_exp), ca.OP_LOG: (1, model_log), ca.OP_SIN: (1, model_sin),
    ca.OP_COS: (1, model_cos), ca.OP_ASSIGN: (1, model_assign),
}


def enclose_models(program: Program, inputs: list) -> list:
    """Second-order Taylor models of every output over B boxes of m symbols.

    Parameters
    ----------
    program : Program
    inputs : list of array_like, one per input, each shape (B, nnz_in, K)
        Each input nonzero as a model (K = 2 + m + m (m + 1) / 2 rows, :class:`Layout`).

    Returns
    -------
    list of numpy.ndarray, one per output, each shape (B, nnz_out, K)
        For every eps in [-1, 1]^m and all input functions within their models, each output
        nonzero's exact value lies within its model's bound of its polynomial (a model with a
        NaN bounds nothing).
    """
    inputs = [np.asarray(x, float) for x in inputs]
    if len(inputs) != len(program.input_sizes):
        raise ValueError(f"{program.name}: expected {len(program.input_sizes)} inputs")
    count, rows = inputs[0].shape[0], inputs[0].shape[2]
    layout_of(rows)
    for i, x in enumerate(inputs):
        if x.shape != (count, program.input_sizes[i], rows):
            raise ValueError(f"{program.name}: input {i} must have shape ({count}, {program.input_sizes[i]}, {rows})")
        if np.any(~(x[..., -1] >= 0)):
            raise ValueError(f"{program.name}: input {i} has a negative (or NaN) error bound")
    registers = [None] * program.registers
    outputs = [np.zeros((rows, count, size)) for size in program.output_sizes]
    columns = [np.ascontiguousarray(x.transpose(1, 2, 0)) for x in inputs]  # (nonzero, K, B)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        for code, args, res, constant in program.instructions:
            if code == ca.OP_CONST:
                register = np.zeros((rows, count))
                register[0] = constant
                registers[res[0]] = register
            elif code == ca.OP_INPUT:
                registers[res[0]] = columns[args[0]][args[1]]
            elif code == ca.OP_OUTPUT:
                outputs[res[0]][:, :, res[1]] = registers[args[0]]
            else:
                arity, operation = MODEL_OPERATIONS[code]
                registers[res[0]] = operation(registers[args[0]], registers[args[1]]) if arity == 2 else \
                    operation(registers[args[0]])
    return [out.transpose(1, 2, 0) for out in outputs]
