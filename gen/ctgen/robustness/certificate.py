"""Robustness, certificate: the linearised loop along one reference trajectory, searched and proven.

``ctgen robustness SPEC --trajectory csv --trajectory-file F --uncertain ...`` asks the region
analysis's question (:mod:`ctgen.robustness.region`) along one reference only: the operating
points are the reference's samples (qr, dqr, ddqr at each t) instead of a Sobol region, and the
ray search runs on them as for a region (its refinement moves along the reference, between
samples, instead of through a box). Beside that searched interval, a *certificate*: an interval
of each uncertain quantity, along the same rays, over which it is proven that

    F(x_r(t), theta) is Hurwitz for every t in [t_0, t_N] and every theta in the interval,

where x_r(t) = (q_r, dq_r, ddq_r)(t) is the reference between samples as the C runtime
interpolates it (the quintic Hermite of runtime_c/trajectory.c, ``quintic_hermite``) and F the
frozen-time linearisation of the loop (plant at theta, controller nominal; Egeland's eqs 17-22,
:func:`ctgen.codegen.linearise.plant_controller_point`). How:

1. **Boxes.** (t, theta) is covered by boxes: a sub-interval [u_a, u_b] of one sample interval
   (t = t_k + u T_k) times a sub-box of the quantities' values. A box that fails is halved
   along the direction with the largest share of its enclosure's width (along all of them
   where the Taylor models' remainder dominates), to MAX_DEPTH halvings, lowest values first,
   within a budget of boxes per ray (MAX_BOXES by default).
2. **The reference over a box.** The interpolant's derivatives of orders 0..5 over [u_a, u_b]
   are enclosed by their Bernstein coefficients (a polynomial on [0, 1] lies between its
   smallest and largest Bernstein coefficient), computed in interval arithmetic from the samples
   (:func:`reference_program`); with them x_r(t) = (q, dq, ddq) over the box is a second-order
   Taylor model in eps_t = (t - t_c) / r_t with a proven remainder (:func:`reference_models`).
3. **F over a box**, by second-order Taylor models (:func:`ctgen.robustness.interval.enclose_models`)
   of the SX graph of the linearisation, in the symbols eps_t and eps_j = (theta_j - theta_c) / r_j:
   each entry of F is c + sum a_i eps_i + sum a_ij eps_i eps_j within a bound e that holds on the
   whole box. Plain interval arithmetic on this graph (its unrolled LDL^T solve, the payload's
   merged inertia) loses every cancellation and does not even keep the pivots away from 0 on
   the Panda; the Taylor models keep the signed terms to second order, so only third-order
   terms are overestimated. This gives F_mid and an elementwise radius R with F(t, theta) in
   [F_mid - R, F_mid + R] (:func:`matrix_enclosure`).
4. **Hurwitz for every matrix in [F_mid - R, F_mid + R]**, by either of two bounds:
   Bauer-Fike in the eigenbasis of F_mid = V diag(lambda) V^-1 (:func:`eigenbasis_bound`:
   Gerschgorin's discs of V^-1 F V, whose radii are at most the row sums of
   |V^-1| (|F_mid V - V Lambda| + R |V|), the elementwise form of max Re(lambda) + kappa(V) ||E||_2),
   or a Lyapunov function (:func:`lyapunov_bounds`): P from G_mid^T P + P G_mid = -I in the
   gain-scaled coordinates of :mod:`ctgen.robustness.gerschgorin`, and
   lambda_max(G_mid^T P + P G_mid) + rho(R_G^T |P| + |P| R_G) < 0 with P positive definite. The
   second is needed near the nominal value, where F is close to the nominal loop, whose double
   poles -kv/2 are defective (kappa(V) unbounded): there Bauer-Fike cannot certify anything.

The certified interval of a ray is [theta_0, theta_0 + S d] with S the largest scale whose
boxes are all certified, never beyond the searched end (S is capped by it: a searched
failure is a real one). What the certificate covers: the frozen-time eigenvalues of F along the
reference, at every t of [t_0, t_N] (between samples too) and every value in the interval. What
it does not: the stability of the time-varying linear loop x' = F(x_r(t), theta) x (frozen-time
eigenvalues are neither necessary nor sufficient for that, unless F varies slowly enough), nor
of the nonlinear loop, nor the reference outside [t_0, t_N]. Floating point: every enclosure is
rounded outwards; the eigendecompositions and the Lyapunov solutions are floating-point and
their bounds carry a relative margin EIGEN_SAFETY (boxes whose eigenvector matrix has a
condition number above MAX_CONDITION are left to the Lyapunov bound).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np
import scipy.linalg
from scipy import optimize

from ctgen.codegen import linearise
from ctgen.codegen.pipeline import GenerationOptions, symbolic_model
from ctgen.robustness import distributed, gerschgorin, interval, region, sweep
from ctgen.simulate.reference_csv import ReferenceSamples
from ctgen.spec.types import RobotSpec
from ctgen.spec.uncertain import UncertainModel

#: Halvings of a box (in time and in the quantities together) before it counts as failed.
MAX_DEPTH = 30
#: The direction code of a halving along every direction at once.
EVERY = -1
#: Boxes examined per ray by default (about a minute for a 6-joint arm on one core); beyond,
#: the certificate ends below the first box left unresolved.
MAX_BOXES = 50_000
#: Boxes per evaluation of the Taylor models (numpy arrays of this length per register row).
BATCH = 4096
#: Relative margin on the bounds computed from floating-point eigendecompositions and
#: Lyapunov solutions (their rounding is about kappa eps = 1e-8 at MAX_CONDITION).
EIGEN_SAFETY = 1e-6
#: Eigenvector matrices worse conditioned than this are left to the Lyapunov bound.
MAX_CONDITION = 1e8
#: Relative allowance for the residual F_mid V - V Lambda computed in floating point (2n + 1
#: terms per entry, each within 2^-53).
ROUNDING = 1e-12
#: At most this many quantities in a certified box: the Taylor models of P quantities have
#: 1 + P symbols and (P + 2)(P + 3) / 2 rows, and the box 2^P times the cells; beyond, each
#: quantity alone is certified and the box is not.
MAX_CERTIFIED_QUANTITIES = 2
#: Points of the interpolant per sample interval scanned by the search's refinement, before
#: a bounded scalar optimisation about the best.
REFINE_GRID = 16
#: Derivative orders of the reference enclosed: q to its fifth derivative (the operating
#: point (q, dq, ddq) and its derivatives along t to the third, for the Taylor models).
ORDERS = 6

COVERS = ("the frozen-time eigenvalues of the linearised loop F(x_r(t), theta) are in the open left half-plane "
          "for every t in [t_0, t_N] on the quintic Hermite interpolant of the samples (between samples "
          "included) and every value of the uncertain quantities in the certified interval")
DOES_NOT_COVER = ("the stability of the time-varying linear loop x' = F(x_r(t), theta) x (frozen-time "
                  "eigenvalues are neither necessary nor sufficient for it), the nonlinear loop, and the reference "
                  "outside [t_0, t_N]")


# -- the reference between samples -------------------------------------------------------------


def hermite_coefficients(p0, v0, a0, p1, v1, a1, T) -> list:
    """Power-basis coefficients c_0..c_5 in u = (t - t_k) / T of runtime_c's quintic Hermite
    (``quintic_hermite``): position, velocity and acceleration p, v, a at both ends of an
    interval of length T (s). Works on numbers, numpy arrays and casadi SX alike."""
    dp, tv0, tv1, ta0, ta1 = p1 - p0, T * v0, T * v1, T * T * a0, T * T * a1
    return [p0, tv0, 0.5 * ta0,
            10 * dp - 6 * tv0 - 4 * tv1 - 1.5 * ta0 + 0.5 * ta1,
            -15 * dp + 8 * tv0 + 7 * tv1 + 1.5 * ta0 - ta1,
            6 * dp - 3 * tv0 - 3 * tv1 - 0.5 * ta0 + 0.5 * ta1]


def derivative(coefficients: list) -> list:
    """Coefficients of the derivative of sum_k c_k u^k."""
    return [k * c for k, c in enumerate(coefficients)][1:]


def compose_affine(coefficients: list, offset, scale) -> list:
    """Coefficients in s of P(offset + scale s), by Horner's scheme on polynomials."""
    out = [coefficients[-1]]
    for c in reversed(coefficients[:-1]):
        shifted = [o * offset for o in out] + [0]
        for k, o in enumerate(out):
            shifted[k + 1] = shifted[k + 1] + o * scale
        shifted[0] = shifted[0] + c
        out = shifted
    return out


def bernstein(coefficients: list) -> list:
    """Bernstein coefficients on [0, 1] of sum_k c_k s^k (degree d = len - 1):
    b_j = sum_{k <= j} C(j, k) / C(d, k) c_k, written with integer constants and one division
    each, so that interval arithmetic on them is exact up to its own outward rounding."""
    d = len(coefficients) - 1
    return [sum((math.comb(j, k) * coefficients[k]) / math.comb(d, k) for k in range(j + 1)) for j in range(d + 1)]


def _power(x, m: int):
    """x^m as a product (an integer power has no interval operation of its own)."""
    out = x
    for _ in range(m - 1):
        out = out * x
    return out


@lru_cache(maxsize=None)
def reference_program(n: int) -> interval.Program:
    """Interval program of the reference's Bernstein coefficients over a sub-interval.

    Inputs p0, v0, a0, p1, v1, a1 (n each: the samples at both ends), T (the interval's length,
    s), u_a and w = u_b - u_a (the sub-interval of u in [0, 1]); output m (0 .. ORDERS - 1) holds
    the Bernstein coefficients of the m-th time derivative of q_r on it (rad/s^m), 6 - m per joint
    (the quintic's derivative of order m has degree 5 - m), joint-major.
    """
    ends = [ca.SX.sym(name, n) for name in ("p0", "v0", "a0", "p1", "v1", "a1")]
    T, ua, w = ca.SX.sym("T"), ca.SX.sym("ua"), ca.SX.sym("w")
    outputs = []
    for m in range(ORDERS):
        per_joint = []
        for i in range(n):
            c = hermite_coefficients(*(e[i] for e in ends), T)
            for _ in range(m):
                c = derivative(c)
            scale = _power(T, m)
            per_joint += [b / scale if m else b for b in bernstein(compose_affine(c, ua, w))]
        outputs.append(ca.vertcat(*per_joint))
    return interval.Program.of(ca.Function("reference_bernstein", [*ends, T, ua, w], outputs))


def reference_enclosure(samples: ReferenceSamples, k: np.ndarray, ua: np.ndarray,
                        ub: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Enclosures of the reference's derivatives over sub-intervals, shape (B, ORDERS, n) each.

    Parameters
    ----------
    samples : ReferenceSamples
    k : numpy.ndarray of int, shape (B,)
        Sample interval of each box: [t_k, t_{k+1}].
    ua, ub : numpy.ndarray, shape (B,)
        The sub-interval of u = (t - t_k) / T_k, 0 <= ua <= ub <= 1 (ua == ub: a point).

    Returns
    -------
    lower, upper : numpy.ndarray
        Derivative m of q_r (rad/s^m) lies in [lower[:, m], upper[:, m]] for every t of the box.
    """
    n = samples.nq
    T = samples.t[k + 1] - samples.t[k]  # within an ulp of the exact difference: widened by one
    ends = [samples.qr[k], samples.dqr[k], samples.ddqr[k], samples.qr[k + 1], samples.dqr[k + 1], samples.ddqr[k + 1]]
    lower = ends + [interval.down(T)[:, None], ua[:, None], (ub - ua)[:, None]]
    upper = ends + [interval.up(T)[:, None], ua[:, None], (ub - ua)[:, None]]
    lo, hi = interval.enclose(reference_program(n), lower, upper)
    count = len(k)
    return (np.stack([x.reshape(count, n, -1).min(axis=-1) for x in lo], axis=1),
            np.stack([x.reshape(count, n, -1).max(axis=-1) for x in hi], axis=1))


def interpolate(samples: ReferenceSamples, t) -> np.ndarray:
    """The reference (q_r, dq_r, ddq_r) at times t, shape (len(t), 3n): runtime_c's quintic
    Hermite between samples, in floating point (t clipped to [t_0, t_N])."""
    t = np.clip(np.atleast_1d(np.asarray(t, float)), samples.t[0], samples.t[-1])
    k = np.clip(np.searchsorted(samples.t, t, side="right") - 1, 0, len(samples.t) - 2)
    T = (samples.t[k + 1] - samples.t[k])[:, None]
    u = ((t - samples.t[k]) / T[:, 0])[:, None]
    c = hermite_coefficients(samples.qr[k], samples.dqr[k], samples.ddqr[k], samples.qr[k + 1],
                             samples.dqr[k + 1], samples.ddqr[k + 1], T)
    out = []
    for m in range(3):
        out.append(sum(ck * u ** j for j, ck in enumerate(c)) / T ** m)
        c = derivative(c)
    return np.concatenate(out, axis=1)


def points_of(samples: ReferenceSamples) -> np.ndarray:
    """The reference's samples as operating points (N, 3n): (qr, dqr, ddqr) at each t."""
    return np.concatenate([samples.qr, samples.dqr, samples.ddqr], axis=1)


def bounding_region(samples: ReferenceSamples) -> region.Region:
    """The smallest region holding every sample (what the JSON's ``region`` reports)."""
    return region.Region(samples.qr.min(axis=0), samples.qr.max(axis=0), np.abs(samples.dqr).max(axis=0),
                         np.abs(samples.ddqr).max(axis=0))


# -- the search along the reference ------------------------------------------------------------


class TrajectoryAnalysis(region.Analysis):
    """The region analysis at a reference's samples, refining along the reference: the worst
    point of a ray is a local maximum of the margin over t on the interpolant (between samples),
    not over a box of (q, dq, ddqr)."""

    def __init__(self, model: UncertainModel, loop: region.Loop, samples: ReferenceSamples,
                 runner: distributed.Runner, chunk: int = region.CHUNK):
        super().__init__(model, loop, bounding_region(samples), runner, chunk)
        self.samples = samples
        self.times = {row.tobytes(): float(t) for row, t in zip(points_of(samples), samples.t)}

    def time_of(self, x: np.ndarray) -> float:
        """The reference's time at the operating point x (a sample or a refined point)."""
        return self.times[np.ascontiguousarray(x, float).tobytes()]

    def at(self, t: float) -> np.ndarray:
        """The operating point at time t on the interpolant, remembered with its time."""
        x = interpolate(self.samples, [t])[0]
        self.times[x.tobytes()] = float(t)
        return x

    def refine(self, starts: np.ndarray, theta: np.ndarray, method: int) -> tuple[np.ndarray, float]:
        """The best local maximum over t of the margin at ``theta``, from each start's time,
        within the sample intervals beside it (a grid, then a bounded scalar search)."""
        t_all = self.samples.t
        best_x, best = None, -np.inf
        for x0 in starts:
            t0 = self.time_of(x0)
            low = t_all[max(np.searchsorted(t_all, t0, side="left") - 1, 0)]
            high = t_all[min(np.searchsorted(t_all, t0, side="right"), len(t_all) - 1)]
            grid = np.linspace(low, high, 2 * REFINE_GRID + 1)
            values = self._margins_at(np.append(grid, t0), theta, method)
            k = int(np.argmax(values[:-1]))
            step = grid[1] - grid[0]
            found = optimize.minimize_scalar(lambda t: -self._margins_at(np.array([t]), theta, method)[0],
                                             bounds=(max(grid[k] - step, low), min(grid[k] + step, high)),
                                             method="bounded", options={"xatol": 1e-9 * max(high - low, 1e-300)})
            candidates = [(values[-1], t0), (values[k], grid[k]), (-found.fun, float(found.x))]
            value, t = max(candidates, key=lambda c: c[0])
            if value > best:
                best, best_x = value, self.at(t)
        return best_x, float(best)

    def _margins_at(self, t: np.ndarray, theta: np.ndarray, method: int) -> np.ndarray:
        x = interpolate(self.samples, t)
        return self.evaluate(x, np.tile(theta, (len(x), 1)))[:, method]


# -- the linearisation over a box, as second-order Taylor models ------------------------------------


def loop_program(model: UncertainModel, loop: region.Loop) -> interval.Program:
    """The interval program of the linearisation (x = [q; dq; ddq], theta) -> A = [vec A1; vec A2]
    (2 n^2, column-major) of :func:`linearise.plant_controller_point`, with the plant's
    p = p_0 + D (theta - theta_0) and the gains and the controller's p_0 as constants."""
    symbolic = symbolic_model(model.spec, GenerationOptions(symbolic_parameters=True))
    point = linearise.plant_controller_point(symbolic)
    n = symbolic.nq
    x, theta = ca.SX.sym("x", 3 * n), ca.SX.sym("theta", len(model.uncertain))
    p = ca.DM(model.nominal_p) + ca.mtimes(ca.DM(model.directions), theta - ca.DM(model.nominal))
    A1, A2 = point(x[:n], x[n:2 * n], x[2 * n:], ca.DM(loop.kp), ca.DM(loop.kv), ca.DM(loop.pc), p)
    return interval.Program.of(ca.Function("loop_A", [x, theta], [ca.vertcat(ca.vec(A1), ca.vec(A2))]))


def reference_models(samples: ReferenceSamples, boxes: Boxes, layout: interval.Layout) -> np.ndarray:
    """The operating point over each box's time as a Taylor model in eps_t (symbol 0), shape
    (B, 3n, K) (:class:`ctgen.robustness.interval.Layout`).

    With r_t half the box's length and t = t_c + r_t eps_t: x(t) = x(t_c) + x'(t_c) r_t eps_t +
    x''(t_c) r_t^2 eps_t^2 / 2 + rho, |rho| <= max |x'''| r_t^3 / 6 over the box (Taylor's theorem;
    x = (q, dq, ddq) of the interpolant, x' = (dq, ddq, jerk), and so on to the fifth derivative
    of q, a constant on each sample interval). The derivatives at t_c are enclosed at that point
    and x''' over the box (:func:`reference_enclosure`); their widths and the roundings go into
    the bound.
    """
    n, count = samples.nq, len(boxes)
    T = samples.t[boxes.k + 1] - samples.t[boxes.k]
    middle = (boxes.ua + boxes.ub) / 2
    lo, hi = reference_enclosure(samples, boxes.k, boxes.ua, boxes.ub)
    c_lo, c_hi = reference_enclosure(samples, boxes.k, middle, middle)
    r = interval.up(interval.up(T) * ((boxes.ub - boxes.ua) / 2))[:, None]

    def stacked(e, first):
        return e[:, first:first + 3].reshape(count, 3 * n)

    def centre_and_radius(first):
        low, high = stacked(c_lo, first), stacked(c_hi, first)
        centre = (low + high) / 2
        return centre, np.maximum(high - centre, centre - low)

    (x0, e0), (x1, e1), (x2, e2) = (centre_and_radius(k) for k in range(3))
    slope, curvature = x1 * r, x2 * (r * r / 2)
    third = interval.magnitude(stacked(lo, 3), stacked(hi, 3))
    error = (e0 + e1 * r + e2 * (r * r / 2) + third * (r * r * r / 6)
             + 2 * interval.ULP * (np.abs(x0) + np.abs(slope) + np.abs(curvature)))
    models = np.zeros((count, 3 * n, layout.rows))
    models[..., 0], models[..., 1], models[..., 1 + layout.symbols] = x0, slope, curvature
    models[..., -1] = error * (1 + interval.ERROR_ROUNDING) + interval.ERROR_TINY
    return models


def parameter_models(boxes: Boxes, active: tuple, layout: interval.Layout) -> np.ndarray:
    """Every quantity over each box as a Taylor model (B, P, K): theta_mid + r_j eps_{1+j} for the
    varied ones (r_j rounded up so that the model holds the box's [low, high]), the nominal
    for the others."""
    count, P = boxes.low.shape
    models = np.zeros((count, P, layout.rows))
    middle = (boxes.low + boxes.high) / 2
    models[..., 0] = middle
    for symbol, j in enumerate(active):
        models[:, j, 2 + symbol] = interval.up(np.maximum(boxes.high[:, j] - middle[:, j],
                                                          middle[:, j] - boxes.low[:, j]))
    return models


def matrix_enclosure(models: np.ndarray, layout: interval.Layout) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(middle, radius, shares) of Taylor models of entries (B, E, K): every value lies within
    radius of middle (eps_i^2 in [0, 1] moves the middle by half of a_ii); shares (B, E, m) is
    each symbol's part of the radius (its linear and square terms, half of its cross terms)."""
    squares = models[..., layout.squares]
    middle = models[..., 0] + squares.sum(axis=-1) / 2
    linear = np.abs(models[..., layout.linear])
    crosses = np.abs(models[..., layout.crosses])
    radius = (linear.sum(axis=-1) + crosses.sum(axis=-1) + np.abs(squares).sum(axis=-1) / 2 + models[..., -1]
              + interval.ULP * (np.abs(models[..., 0]) + np.abs(squares).sum(axis=-1)))
    shares = linear + np.abs(squares) / 2
    for k, (i, j) in enumerate(p for p in layout.pairs if p[0] != p[1]):
        shares[..., i] += crosses[..., k] / 2
        shares[..., j] += crosses[..., k] / 2
    return middle, interval.up(radius * (1 + interval.ERROR_ROUNDING)), shares


def system(flat: np.ndarray, n: int) -> np.ndarray:
    """F (B, 2n, 2n) from A = [vec A1; vec A2] (B, 2 n^2, column-major): eqs (19)-(22)."""
    A1 = flat[:, :n * n].reshape(-1, n, n).transpose(0, 2, 1)
    A2 = flat[:, n * n:].reshape(-1, n, n).transpose(0, 2, 1)
    return gerschgorin.interleave(A1, A2)


def radius_matrix(flat: np.ndarray, n: int) -> np.ndarray:
    """The radius (B, 2n, 2n) of F's enclosure from that of A (the 0 and 1 entries are exact)."""
    F = system(flat, n)
    F[:, 0::2, 1::2] = 0.0
    return F


def eigenbasis_bound(F: np.ndarray, R: np.ndarray) -> np.ndarray:
    """An upper bound (B,) on Re(mu) over every eigenvalue mu of every matrix within R of F.

    With F V = V Lambda + E_r (the computed eigendecomposition and its residual), V^-1 (F + E) V
    = Lambda + V^-1 E_r + V^-1 E V; Gerschgorin's discs of it, by rows and by columns, give
    max_i Re(lambda_i) + (sum of row or column i of K), K = |V^-1| (|E_r| + R |V|) (1 + EIGEN_SAFETY):
    the elementwise form of Bauer-Fike's max Re(lambda) + kappa(V) ||E||_2. inf where the
    eigenvector matrix is worse conditioned than MAX_CONDITION.
    """
    lam, V = np.linalg.eig(F)
    with np.errstate(all="ignore"):
        W = _inverses(V)
        absV = np.abs(V)
        residual = np.abs(F @ V - V * lam[:, None, :]) + ROUNDING * (np.abs(F) @ absV + absV * np.abs(lam)[:, None, :])
        K = (np.abs(W) @ (residual + R @ absV)) * (1 + EIGEN_SAFETY)
        rows = (lam.real + K.sum(axis=-1)).max(axis=-1)
        columns = (lam.real + K.sum(axis=-2)).max(axis=-1)
        condition = np.abs(V).sum(axis=-2).max(axis=-1) * np.abs(W).sum(axis=-2).max(axis=-1)
    bound = np.minimum(rows, columns)
    return np.where(np.isfinite(bound) & (condition < MAX_CONDITION), bound, np.inf)


def _inverses(V: np.ndarray) -> np.ndarray:
    """V^-1 for each matrix of V (B, k, k); NaN for a singular one (a defective F_mid)."""
    try:
        return np.linalg.inv(V)
    except np.linalg.LinAlgError:
        out = np.full_like(V, np.nan)
        for b, matrix in enumerate(V):
            try:
                out[b] = np.linalg.inv(matrix)
            except np.linalg.LinAlgError:
                pass
        return out


def gain_scaling(kp: np.ndarray) -> np.ndarray:
    """Per state [q1, dq1, ...], the scaling z = diag(s) x with s = (1, kp_i^-1/2) that makes the
    nominal blocks [[0, kp_i^1/2], [-kp_i^1/2, -kv_i]] (:mod:`ctgen.robustness.gerschgorin`)."""
    return np.ravel(np.column_stack([np.ones(len(kp)), 1 / gerschgorin.gain_scaling(kp)]))


def lyapunov_solution(G: np.ndarray) -> np.ndarray:
    """P with G^T P + P G = -I (Bartels-Stewart, scipy), symmetrised; NaN where G is not finite
    or the solver fails. Any symmetric P serves :func:`lyapunov_bounds`, which checks what it
    uses: the solution's accuracy matters for the bound's tightness only."""
    if not np.isfinite(G).all():
        return np.full_like(G, np.nan)
    try:
        P = scipy.linalg.solve_continuous_lyapunov(G.T, -np.eye(len(G)))
    except (ValueError, np.linalg.LinAlgError, scipy.linalg.LinAlgError):
        return np.full_like(G, np.nan)
    return (P + P.T) / 2


def lyapunov_bounds(F: np.ndarray, R: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Per box (B,), a number below 0 only if every matrix within R of F (B, 2n, 2n) is Hurwitz.

    In the scaled coordinates (G = S F S^-1, R_G = S R S^-1, S = diag(scale)), with P from
    :func:`lyapunov_solution`: for every G + E with |E| <= R_G, (G + E)^T P + P (G + E) has its
    largest eigenvalue below lambda_max(G^T P + P G) + rho(R_G^T |P| + |P| R_G) (|E^T P + P E| is
    below that nonnegative matrix elementwise, and rho grows with the entries of a nonnegative
    matrix); below 0 with P positive definite, z^T P z is a Lyapunov function of every frozen
    matrix in the box. The floating-point parts (P's eigenvalues, the products, the symmetric
    eigenvalues) carry EIGEN_SAFETY.
    """
    ratio = scale[:, None] / scale[None, :]
    G, RG = F * ratio, R * ratio
    P = np.stack([lyapunov_solution(g) for g in G])
    finite = np.isfinite(P).all(axis=(1, 2)) & np.isfinite(RG).all(axis=(1, 2))
    out = np.full(len(F), np.inf)
    if not finite.any():
        return out
    G, RG, P = G[finite], RG[finite], P[finite]
    size = np.linalg.norm(P, axis=(1, 2))
    positive = np.linalg.eigvalsh(P)[:, 0] > EIGEN_SAFETY * size
    Q = np.swapaxes(G, 1, 2) @ P + P @ G
    K = np.swapaxes(RG, 1, 2) @ np.abs(P) + np.abs(P) @ RG
    slack = EIGEN_SAFETY * (2 * np.linalg.norm(G, axis=(1, 2)) * size + np.linalg.norm(K, axis=(1, 2)))
    bound = np.linalg.eigvalsh((Q + np.swapaxes(Q, 1, 2)) / 2)[:, -1] + np.linalg.eigvalsh(K)[:, -1] + slack
    out[finite] = np.where(positive, bound, np.inf)
    return out


# -- boxes ---------------------------------------------------------------------------------------


@dataclass
class Boxes:
    """A set of B boxes of (t, theta).

    Attributes
    ----------
    k : numpy.ndarray of int, (B,)
        Sample interval.
    ua, ub : numpy.ndarray, (B,)
        Sub-interval of u in [0, 1] (dyadic: halving is exact).
    low, high : numpy.ndarray, (B, P)
        The quantities' values (every quantity; those not varied at their nominal).
    depth : numpy.ndarray of int, (B,)
        Halvings so far.
    """

    k: np.ndarray
    ua: np.ndarray
    ub: np.ndarray
    low: np.ndarray
    high: np.ndarray
    depth: np.ndarray

    def __len__(self) -> int:
        return len(self.k)

    def take(self, rows) -> Boxes:
        return Boxes(self.k[rows], self.ua[rows], self.ub[rows], self.low[rows], self.high[rows], self.depth[rows])

    @staticmethod
    def join(parts: list) -> Boxes:
        return Boxes(*(np.concatenate([getattr(b, f) for b in parts]) for f in ("k", "ua", "ub", "low", "high",
                                                                              "depth")))


@dataclass(frozen=True)
class Target:
    """What one certificate is about: the sub-boxes theta_0 + s (box - theta_0), 0 <= s <= S.

    Attributes
    ----------
    nominal, low, high : numpy.ndarray, (P,)
        theta_0 and the box (low <= nominal <= high; equal ends for a quantity not varied).
    cap : float
        The searched scale: S never exceeds it.
    """

    nominal: np.ndarray
    low: np.ndarray
    high: np.ndarray
    cap: float

    def at(self, s: float) -> tuple[np.ndarray, np.ndarray]:
        """The sub-box at scale s."""
        return self.nominal + s * (self.low - self.nominal), self.nominal + s * (self.high - self.nominal)

    def touch(self, boxes: Boxes) -> np.ndarray:
        """Per box, the smallest s whose sub-box meets it (B,): per quantity 0 if the box holds
        theta_0, else the scale at which the sub-box reaches the box's nearer end (inf if the
        sub-box never grows that way); the largest over the quantities."""
        nominal = self.nominal[None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            above = np.where(self.high > self.nominal, (boxes.low - nominal) / (self.high - self.nominal), np.inf)
            below = np.where(self.low < self.nominal, (nominal - boxes.high) / (self.nominal - self.low), np.inf)
        each = np.where(boxes.low > nominal, above, np.where(boxes.high < nominal, below, 0.0))
        return each.max(axis=1) if each.shape[1] else np.zeros(len(boxes))


def initial_boxes(samples: ReferenceSamples, target: Target) -> Boxes:
    """Per sample interval (u in [0, 1]), the sub-box at the cap cut into equal cells along each
    varied quantity, about BATCH boxes in all (one batch: no evaluation is spent on boxes that
    are too large to hold anything)."""
    intervals = len(samples.t) - 1
    active = np.flatnonzero(target.high > target.low)
    cells = max(1, int((BATCH / intervals) ** (1 / max(len(active), 1))))
    low, high = target.at(target.cap)
    edges = [np.linspace(low[j], high[j], cells + 1) for j in active]
    corners = np.array(list(np.ndindex(*(cells,) * len(active)))).reshape(-1, len(active))
    lower, upper = np.tile(low, (len(corners), 1)), np.tile(high, (len(corners), 1))
    for column, j in enumerate(active):
        lower[:, j], upper[:, j] = edges[column][corners[:, column]], edges[column][corners[:, column] + 1]
    count = intervals * len(corners)
    return Boxes(np.repeat(np.arange(intervals), len(corners)), np.zeros(count), np.ones(count),
                 np.tile(lower, (intervals, 1)), np.tile(upper, (intervals, 1)), np.zeros(count, dtype=int))


def _halve(boxes: Boxes, direction: np.ndarray) -> Boxes:
    """Each box halved along ``direction`` (B,) (0: time, 1 + j: column j of ``boxes.low``)."""
    first, second = boxes.take(slice(None)), boxes.take(slice(None))
    timed = direction == 0
    middle = (boxes.ua + boxes.ub) / 2
    first.ub = np.where(timed, middle, boxes.ub)
    second.ua = np.where(timed, middle, boxes.ua)
    rows = np.flatnonzero(~timed)
    column = direction[rows] - 1
    cut = (boxes.low[rows, column] + boxes.high[rows, column]) / 2
    first.high = boxes.high.copy()
    second.low = boxes.low.copy()
    first.high[rows, column] = cut
    second.low[rows, column] = cut
    first.depth = second.depth = boxes.depth + 1
    return Boxes.join([first, second])


def split(boxes: Boxes, direction: np.ndarray, active: tuple) -> Boxes:
    """Each box halved along ``direction`` (B,) (0 time, 1 + j column j), or along every
    direction (time and each varied quantity: 2^(1 + m) boxes) where it is EVERY."""
    single = np.flatnonzero(direction != EVERY)
    parts = [_halve(boxes.take(single), direction[single])] if single.size else []
    every = boxes.take(np.flatnonzero(direction == EVERY))
    for d in (0, *(1 + j for j in active)):
        if not len(every):
            break
        every = _halve(every, np.full(len(every), d))
    return Boxes.join(parts + [every])


def halving(shares: np.ndarray, remainder: np.ndarray, active: tuple) -> np.ndarray:
    """The direction to halve each box in (B,): 0 time, 1 + j quantity j (a column of
    ``boxes.low``), the one with the largest share of the radius's polynomial part; EVERY
    direction where the remainder of the Taylor models (which no one direction owns) is the
    larger part or the enclosure is not finite."""
    finite = np.isfinite(shares).all(axis=1) & np.isfinite(remainder)
    choice = np.argmax(np.where(finite[:, None], shares, 0.0), axis=1)
    direction = np.where(choice == 0, 0, 1 + np.array(active)[np.maximum(choice - 1, 0)])
    return np.where(finite & (remainder <= shares.sum(axis=1)), direction, EVERY)


class Certifier:
    """Certifies targets along one reference (module docstring): the programs, the samples and
    the counters.

    Parameters
    ----------
    model : UncertainModel
    loop : region.Loop
    samples : ReferenceSamples
    budget : int
        Boxes examined per target at most.
    """

    def __init__(self, model: UncertainModel, loop: region.Loop, samples: ReferenceSamples, budget: int = MAX_BOXES):
        self.model, self.loop, self.samples, self.budget = model, loop, samples, budget
        self.n = samples.nq
        self.scale = gain_scaling(loop.kp)
        self.program = loop_program(model, loop)

    def examine(self, boxes: Boxes, active: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """For each box: certified (B,) bool; by which bound (B,): 0 none, 1 eigenbasis,
        2 Lyapunov; the share of the radius of time and of each varied quantity (B, 1 + m) and
        the rest of it (B,) (the models' remainders), in the gain-scaled Frobenius norm (NaN
        where the enclosure is not finite)."""
        n = self.n
        layout = interval.layout(1 + len(active))
        inputs = [reference_models(self.samples, boxes, layout), parameter_models(boxes, active, layout)]
        middle, radius, share = matrix_enclosure(interval.enclose_models(self.program, inputs)[0], layout)
        F, R = system(middle, n), radius_matrix(radius, n)
        weights = radius_matrix(np.ones((1, 2 * n * n)), n)[0] * (self.scale[:, None] / self.scale[None, :])
        shares = np.stack([np.sqrt(((radius_matrix(share[..., d], n) * weights) ** 2).sum(axis=(1, 2)))
                           for d in range(layout.symbols)], axis=1)
        rest = np.maximum(radius - share.sum(axis=-1), 0.0)
        remainder = np.sqrt(((radius_matrix(rest, n) * weights) ** 2).sum(axis=(1, 2)))
        shares[~(np.isfinite(F).all(axis=(1, 2)) & np.isfinite(R).all(axis=(1, 2)))] = np.nan
        finite = np.isfinite(shares).all(axis=1)
        by = np.zeros(len(boxes), dtype=int)
        rows = np.flatnonzero(finite)
        if rows.size:
            by[rows[eigenbasis_bound(F[rows], R[rows]) < 0]] = 1
        rows = np.flatnonzero(finite & (by == 0))
        if rows.size:
            by[rows[lyapunov_bounds(F[rows], R[rows], self.scale) < 0]] = 2
        return by > 0, by, shares, remainder

    def certify(self, target: Target) -> dict:
        """The largest scale S <= target.cap at which every box is certified (best first: the
        boxes nearest theta_0 are examined first, so a budget spent ends the interval as far out
        as it allows), and the counters."""
        start = time.perf_counter()
        active = tuple(int(j) for j in np.flatnonzero(target.high > target.low))
        state = _Progress(target.cap)
        pool = initial_boxes(self.samples, target) if target.cap > 0 and active else None
        while pool is not None and len(pool):
            pool = pool.take(np.flatnonzero(target.touch(pool) < state.scale))
            if not len(pool):
                break
            order = np.argsort(target.touch(pool), kind="stable")
            size = min(BATCH, self.budget - state.counts["examined"])
            batch, pool = pool.take(order[:size]), pool.take(order[size:])
            failing, direction = self._failing(batch, active, state)
            spent = state.counts["examined"] >= self.budget
            final = (failing.depth >= MAX_DEPTH) | spent
            state.settle(failing.take(np.flatnonzero(final)), target, "the box budget" if spent else
                         "a box at the most halvings", self._describe)
            alive = np.flatnonzero(~final)
            pool = Boxes.join([pool, split(failing.take(alive), direction[alive], active)])
            if spent:  # what is left is unresolved: the interval ends below it
                state.settle(pool, target, "the box budget", self._describe)
                break
            low, high = target.at(state.scale)  # clipped to the sub-box at S: smaller boxes, easier bounds
            pool.low, pool.high = np.maximum(pool.low, low), np.minimum(pool.high, high)
        return {"scale": state.scale, "limited_by": state.limit, "first_failure": state.first_failure,
                "boxes": state.counts, "seconds": time.perf_counter() - start}

    def _failing(self, batch: Boxes, active: tuple, state: _Progress) -> tuple[Boxes, np.ndarray]:
        """The boxes of ``batch`` not certified, and the direction to halve each in (counted)."""
        ok, by, shares, remainder = self.examine(batch, active)
        state.counts["examined"] += len(batch)
        state.counts["eigenbasis"] += int((by == 1).sum())
        state.counts["lyapunov"] += int((by == 2).sum())
        return batch.take(np.flatnonzero(~ok)), halving(shares, remainder, active)[~ok]

    def _describe(self, box: Boxes) -> dict:
        """Where a box is: its times (s) and the values of its quantities."""
        t = self.samples.t
        k = int(box.k[0])
        T = t[k + 1] - t[k]
        return {"t": [float(t[k] + box.ua[0] * T), float(t[k] + box.ub[0] * T)],
                "values": {u.name: [float(box.low[0, j]), float(box.high[0, j])]
                           for j, u in enumerate(self.model.uncertain) if box.high[0, j] > box.low[0, j]}}


class _Progress:
    """A certificate under way: the scale reached, why it stops there, and the counters."""

    def __init__(self, cap: float):
        self.scale, self.first_failure = cap, None
        self.limit = "the searched end" if cap < 1 else "the range's end"
        self.counts = {"examined": 0, "eigenbasis": 0, "lyapunov": 0}

    def settle(self, boxes: Boxes, target: Target, reason: str, describe) -> None:
        """Boxes that stay uncertified end the interval at the lowest scale that meets them."""
        if not len(boxes):
            return
        touch = target.touch(boxes)
        lowest = int(np.argmin(touch))
        if touch[lowest] < self.scale:
            self.scale, self.limit = float(touch[lowest]), reason
            self.first_failure = describe(boxes.take([lowest]))



# -- the whole analysis ----------------------------------------------------------------------------


def _ray_caps(entry: dict, u) -> dict:
    """The searched scale of each side of one quantity's exact interval ({'-': s, '+': s})."""
    (lo, hi), caps = entry["exact"]["interval"], {}
    if u.low < u.nominal:
        caps["-"] = (u.nominal - lo) / (u.nominal - u.low)
    if u.high > u.nominal:
        caps["+"] = (hi - u.nominal) / (u.high - u.nominal)
    return caps


def _side_target(model: UncertainModel, k: int, side: str, cap: float) -> Target:
    nominal = model.nominal
    low, high = nominal.copy(), nominal.copy()
    if side == "-":
        low[k] = model.uncertain[k].low
    else:
        high[k] = model.uncertain[k].high
    return Target(nominal, low, high, min(max(cap, 0.0), 1.0))


def certify_all(certifier: Certifier, result: dict) -> dict:
    """The certificate of every quantity (each side) and of their box; JSON-ready, with the
    searched exact interval beside each certified one, and the summary lines."""
    model = certifier.model
    out = {"covers": COVERS, "does_not_cover": DOES_NOT_COVER, "uncertain": {}}
    for k, u in enumerate(model.uncertain):
        searched = result["uncertain"][u.name]["exact"]["interval"]
        sides = {side: certifier.certify(_side_target(model, k, side, cap))
                 for side, cap in _ray_caps(result["uncertain"][u.name], u).items()}
        low = u.nominal + sides["-"]["scale"] * (u.low - u.nominal) if "-" in sides else u.low
        high = u.nominal + sides["+"]["scale"] * (u.high - u.nominal) if "+" in sides else u.high
        out["uncertain"][u.name] = {"searched": searched, "certified": inside([low, high], searched, u.nominal, u.name),
                                    "sides": sides}
    if "box" in result:
        out["box"] = certify_box(certifier, result["box"]["exact"])
    out["summary"] = certificate_summary(out, result, certifier.samples)
    return out


def certify_box(certifier: Certifier, searched: dict) -> dict:
    """The box of every quantity at the largest certified scale (at most the searched one)."""
    model = certifier.model
    base = {"searched_scale": searched["scale"], "holds_at_every_vertex": searched["holds_at_every_vertex"]}
    if len(model.uncertain) > MAX_CERTIFIED_QUANTITIES:
        return {**base, "certified_scale": None,
                "skipped": f"more than {MAX_CERTIFIED_QUANTITIES} quantities: each is certified alone"}
    low, high = np.array([u.low for u in model.uncertain]), np.array([u.high for u in model.uncertain])
    done = certifier.certify(Target(model.nominal, low, high, min(searched["scale"], 1.0)))
    if not done["scale"] <= searched["scale"]:
        raise RuntimeError("the certified box is larger than the searched one")
    lo, hi = Target(model.nominal, low, high, done["scale"]).at(done["scale"])
    intervals = {u.name: [float(a), float(b)] for u, a, b in zip(model.uncertain, lo, hi)}
    return {**base, "certified_scale": done["scale"], "certified_intervals": intervals,
            **{key: done[key] for key in ("limited_by", "first_failure", "boxes", "seconds")}}


#: Ulps by which a certified end may pass the searched one: the scale is capped at the searched
#: one, and theta_0 + s d computed back from it rounds.
END_ULPS = 4


def inside(certified: list, searched: list, nominal: float, name: str) -> list:
    """``certified`` within ``searched`` (ends within END_ULPS of it are set to it).

    Raises
    ------
    RuntimeError
        Unless searched[0] <= certified[0] <= nominal <= certified[1] <= searched[1] to rounding.
    """
    slack = END_ULPS * np.spacing(max(abs(searched[0]), abs(searched[1]), abs(nominal), 1e-300))
    low, high = certified
    if not (searched[0] - slack <= low <= nominal <= high <= searched[1] + slack):
        raise RuntimeError(f"{name}: the certified interval {certified} is not inside the searched one {searched}")
    return [max(low, searched[0]), min(high, searched[1])]


def _side_text(sides: dict) -> str:
    parts = [f"{side} side: {s['boxes']['examined']} boxes, {s['seconds']:.1f} s, limited by {s['limited_by']}"
             for side, s in sides.items()]
    return "; ".join(parts)


def certificate_summary(certificate: dict, result: dict, samples: ReferenceSamples) -> list[str]:
    """The lines ``ctgen robustness --trajectory`` prints after the searched intervals."""
    t0, t1 = samples.t[0], samples.t[-1]
    lines = [f"certificate along the reference, every t in [{t0:g}, {t1:g}] s (between samples: the quintic "
             "Hermite interpolant):"]
    for name, entry in certificate["uncertain"].items():
        unit = f" {result['uncertain'][name]['unit']}" if result["uncertain"][name]["unit"] else ""
        (a, b), (c, d) = entry["searched"], entry["certified"]
        lines.append(f"  {name:<12} searched {a:.6g} .. {b:.6g}{unit}, certified {c:.6g} .. {d:.6g}{unit} "
                     f"({_side_text(entry['sides'])})")
    if "box" in certificate:
        box = certificate["box"]
        searched = "every vertex" if box["holds_at_every_vertex"] else f"s < {box['searched_scale']:.6g}"
        if box["certified_scale"] is None:
            lines.append(f"  box of all: searched {searched}; not certified ({box['skipped']})")
        else:
            parts = ", ".join(f"{k} {a:.6g}..{b:.6g}" for k, (a, b) in box["certified_intervals"].items())
            lines.append(f"  box of all: searched {searched}; certified s <= {box['certified_scale']:.6g}, every "
                         f"value in: {parts}")
    lines += [
        "  searched: max Re(eig F) < 0 at every sample and at the worst points refined between them; a search, "
        "not a proof",
        f"  certified: proven (Taylor-model enclosures of F over time x value boxes, Bauer-Fike or Lyapunov "
        f"bounds): {COVERS}",
        f"  not covered: {DOES_NOT_COVER}",
    ]
    return lines


#: Points of the interpolant at which ``--plot`` draws the margins along the reference.
FIGURE_POINTS = 601


def figure_data(analysis: TrajectoryAnalysis, result: dict) -> dict:
    """What ``--plot`` draws, per quantity: the exact margin (max Re eig F, 1/s) along the
    reference (FIGURE_POINTS points of the interpolant, between samples too) at each end of
    the searched and of the certified interval (the other quantities nominal)."""
    samples, model = analysis.samples, analysis.model
    t = np.union1d(np.linspace(samples.t[0], samples.t[-1], FIGURE_POINTS), samples.t)
    x = interpolate(samples, t)
    data = {}
    for k, u in enumerate(model.uncertain):
        entry = result["certificate"]["uncertain"][u.name]
        curves = {}
        for label, values in (("searched", entry["searched"]), ("certified", entry["certified"])):
            for value in dict.fromkeys(v for v in values if v != u.nominal):
                theta = np.tile(model.nominal, (len(t), 1))
                theta[:, k] = value
                curves[f"{label} {value:.6g}"] = analysis.evaluate(x, theta)[:, 0].tolist()
        data[u.name] = {"t": t.tolist(), "sample_t": samples.t.tolist(), "margins": curves}
    return data


def analyse(model: UncertainModel, loop: region.Loop, samples: ReferenceSamples, source: str,
            runner: distributed.Runner, budget: int = MAX_BOXES, figures: bool = False) -> dict:
    """The search at the reference's samples and the certificate beside it; JSON-ready (the
    region analysis's keys, plus ``trajectory``, ``certificate`` and, with ``figures``, what
    ``--plot`` draws).

    Parameters
    ----------
    model : UncertainModel
    loop : region.Loop
    samples : ReferenceSamples
    source : str
        The reference's file, for the output.
    runner : distributed.Runner
    budget : int
        Boxes per ray of the certificate (:class:`Certifier`).
    figures : bool
    """
    analysis = TrajectoryAnalysis(model, loop, samples, runner)
    described = {"trajectory": {"file": source, "samples": len(samples.t),
                                "t": [float(samples.t[0]), float(samples.t[-1])]}}
    result = region.analyse_points(analysis, points_of(samples), False, described)
    for entry in list(result["uncertain"].values()) + ([result["box"]] if "box" in result else []):
        for method in region.METHODS:
            point = entry[method].get("worst_point")
            if point is not None:
                at = np.concatenate([point["q"], point["dq"], point["ddqr"]])
                entry[method]["worst_time"] = analysis.times.get(at.tobytes())
    result["trajectory"]["summary"] = (
        f"trajectory: {source}, {len(samples.t)} samples, t in [{samples.t[0]:g}, {samples.t[-1]:g}] s; operating "
        "points: the samples, worst points refined along the quintic Hermite interpolant between them")
    start = time.perf_counter()
    result["certificate"] = certify_all(Certifier(model, loop, samples, budget), result)
    result["certificate"]["seconds"] = time.perf_counter() - start
    if figures:
        result["figures"] = figure_data(analysis, result)
    return result


def study(spec: RobotSpec, ranges: list, kp, kv, samples: ReferenceSamples, source: str, ratio: str = "derived",
          cluster: distributed.Cluster | None = None, budget: int = MAX_BOXES, figures: bool = False) -> region.Study:
    """Resolve the quantities, build the library, run :func:`analyse` (``ctgen robustness
    --trajectory csv``).

    Parameters
    ----------
    spec : RobotSpec
    ranges : list of ctgen.spec.uncertain.UncertainRange
        Empty: ``payload.mass`` from 0 to the arm's moving mass.
    kp, kv : array_like, shape (n,)
        Positive gains (1/s^2, 1/s).
    samples : ReferenceSamples
        The reference (ctgen.simulate.reference_csv.read).
    source : str
        Its file, for the output.
    ratio : {"derived", "printed"}
    cluster : ctgen.robustness.distributed.Cluster, optional
        Where the search's sweeps run (the certificate runs in this process).
    budget : int
        Boxes per ray of the certificate.
    figures : bool
        Also compute what ``--plot`` draws.
    """
    model = region.uncertain_model(spec, ranges)
    loop = region.Loop.of(kp, kv, model.nominal_p, ratio)
    with distributed.Runner(sweep.analysis_library(model.spec), cluster or distributed.Cluster()) as runner:
        result = analyse(model, loop, samples, source, runner, budget, figures)
    return region.Study(result, model, loop, bounding_region(samples))
