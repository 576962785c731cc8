"""Robustness, Egeland (``ctgen robustness``): Egeland's (1986) analysis, sweeps, JSON-ready results.

Two kinds of model error, as in the paper's section 5:

compensation error
    M_C = M, n_C = 0 (Delta n = n): the inclusion radii r_i of eq (42), worst case over
    a box of joint velocities |dq_i| <= b at ddq = 0, swept along two families of
    configurations of the last two joints (j, k) = (n-1, n): link k horizontal,
    q_j + q_k = 0 with q_j from 30 to 150 deg (the paper's Fig. 2), and link j vertical,
    q_j = 90 deg with q_j + q_k from -60 to 60 deg (Fig. 4); and at one point the disks,
    the rigorous region and the exact eigenvalues in the complex plane (Fig. 3).
inertia error
    n_C = n (Delta n = 0), M_C = M with one entry scaled by alpha (M_C[1,1]) or the pair
    M_C[j,k] = M_C[k,j] scaled by beta, at the point with dq = 0, ddq = 0; the range of
    each factor over which three tests hold: the radii (r_i below the nominal decay rate
    |sigma|, the paper's test), the rigorous region (r_i below the stability radius of
    the nominal block, ctgen.robustness.gerschgorin) and the exact eigenvalues (all in Re < 0).

A1 and A2 are evaluated by CasADi ``map`` over batches of the same Function that is
emitted as ``<r>_lin_A1``/``<r>_lin_A2``; radii and eigenvalues are batched numpy.

The sweeps' cost is the configurations times grid^n velocities, and grows with the joints
too. Before any work, :func:`make_settings` estimates it (:func:`sweep_seconds`, a named
per-point cost) and scales a velocity grid that would sweep for more than
MAX_SWEEP_SECONDS down to the largest that fits, with one line in the summary and the
JSON (``velocity_grid_note``) saying so: the Panda's default 5^7 grid, about 24 minutes,
becomes 3^7. Scaled rather than refused, so that a default run of a 7-joint arm gives its
figures; more than MAX_POINTS linearisations, or an --angle-step too fine for even a 2^n
grid, are refused.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ctgen.build.host import compile_function
from ctgen.codegen import linearise
from ctgen.codegen.pipeline import symbolic_model
from ctgen.common import progress
from ctgen.common.errors import UsageError
from ctgen.robustness import gerschgorin
from ctgen.spec.types import RobotSpec

#: Points per CasADi map call: large enough that the call overhead is negligible, small
#: enough that a batch of 6x6 eigenproblems stays a few MB.
BATCH = 16384
#: Eigenvalues closer to the imaginary axis than this (1/s) count as not stable: LAPACK's
#: rounding on matrices of norm ~1e3 is ~1e-12, so this separates a stable pole at the
#: boundary from rounding, and is far below any decay rate of interest.
EXACT_MARGIN = 1e-9
#: Scale factors are scanned out to 1 +- this before a side is called unbounded (null).
SCAN_LIMIT = 100.0
#: Fine scan of the scale factor within 1 +- FINE_SPAN, in FINE_POINTS steps, then
#: geometric steps to SCAN_LIMIT; boundaries are then bisected to BISECTION_STEPS halvings.
FINE_SPAN = 2.0
FINE_POINTS = 4000
COARSE_POINTS = 400
BISECTION_STEPS = 60
#: The paper's configuration families (deg) for the last two joints j, k.
HORIZONTAL_SWEEP = (30.0, 150.0)  # q_j, with q_j + q_k = 0
VERTICAL_HOLD = 90.0  # q_j
VERTICAL_SWEEP = (-60.0, 60.0)  # q_j + q_k
DEFAULT_POINT = (60.0, -60.0)  # q_j, q_k (deg); the other joints 0
#: Most linearisations one analysis may ask for (sweeps times the velocity grid): about
#: ten minutes on two cores for a 3-joint arm (5e6 per minute), an hour and more for 6
#: joints; larger grids are refused before any work rather than run out of time or memory
#: (below it, grids that would sweep for more than MAX_SWEEP_SECONDS are scaled down).
MAX_POINTS = 5e7
#: Estimated time of one swept linearisation (A1, A2, radii and the eigenvalues of F) of a
#: 3-joint arm (s): docs/robustness.md's ``ctgen robustness egeland3 --velocity-grid 11
#: --angle-step 0.1``, 3197062 in 19.1 s on two unloaded cores. A named constant, not a
#: measurement at run time, so that whether a grid is scaled down does not depend on the
#: machine's load.
LINEARISATION_SECONDS = 6e-6
#: ... growing as (n / 3)^LINEARISATION_COST_EXPONENT with the joints: the 2n x 2n
#: eigenproblems dominate (measured side by side under load: 2.9e6 per minute for 3 joints,
#: 5.1e5 for the 6-joint Puma 560 and 2.9e5 for the 7-joint Panda, an exponent of 2.5 to
#: 2.7; 3 errs on the long side).
LINEARISATION_COST_EXPONENT = 3
#: Longest estimated sweep (s): a velocity grid whose sweeps would take longer is scaled
#: down to the largest that fits (:func:`grid_within_time`), with one line saying so; the
#: Panda's default 5^7 grid would take about 24 minutes, 3^7 takes about 40 s.
MAX_SWEEP_SECONDS = 60.0
#: Largest operating-point angle (deg) and velocity bound (rad/s): beyond any joint's
#: motion, and far from where sin, cos and the products of the linearisation lose meaning.
MAX_ANGLE_DEG = 1e4
MAX_VELOCITY = 1e4
#: Largest gain: kp = wn^2 of a loop at 10^4.5 rad/s, beyond any servo; kv^2 + kp stays finite.
MAX_GAIN = 1e9


@dataclass(frozen=True)
class Settings:
    """Everything one analysis depends on.

    Attributes
    ----------
    kp, kv : numpy.ndarray, shape (n,)
        Positive gains (1/s^2, 1/s); the paper's G = [-diag(kp) | -diag(kv)].
    point : numpy.ndarray, shape (n,)
        Operating point (rad).
    velocity_bound : float
        Half-width b of the velocity box |dq_i| <= b (rad/s).
    velocity_grid : int
        Points per axis of the velocity box (vertices included).
    angle_step : float
        Step of the sweeps (deg).
    ratio : {"derived", "printed"}
        Reading of eq (42), see ctgen.robustness.gerschgorin.
    pair : tuple of int
        The last two joints (0-based) the sweeps and beta act on.
    """

    kp: np.ndarray
    kv: np.ndarray
    point: np.ndarray
    velocity_bound: float
    velocity_grid: int
    angle_step: float
    ratio: str
    pair: tuple
    grid_note: str = ""


def batch_size(total: int) -> int:
    """The states per compiled call for ``total`` states: the power of two that holds them
    (at least 256), at most BATCH, so that a sweep compiles a few sizes, not one per call."""
    return min(BATCH, max(256, 1 << max(total - 1, 1).bit_length()))


class LoopEvaluator:
    """Batched A1, A2 of a robot's linearised closed loop (ctgen.codegen.linearise), numbers
    compiled in, evaluated by the loop compiled to C over a batch of states per call
    (:func:`ctgen.build.host.compile_function`): numpy arrays in and out, about 8 times
    the rate of CasADi's own evaluator of the mapped function (docs/robustness.md's
    ``ctgen robustness egeland3 --velocity-grid 11 --angle-step 0.1``: A1 and A2 alone
    1.36e8 linearisations per minute against 1.67e7, one machine, not side by side).

    The controller's model is the robot's own, or ``controller``'s (a second spec with the
    same joints), in either case scaled by mc_scale and nc_scale.
    """

    def __init__(self, spec: RobotSpec, controller: RobotSpec | None = None):
        if controller is not None and controller.nq != spec.nq:
            raise UsageError(f"--controller-spec {controller.source}: the controller's model has {controller.nq} "
                             f"joints, the plant {spec.nq}")
        model = symbolic_model(spec)
        if controller is None:
            loop = linearise.scaled_own_model(model)
        else:
            other = symbolic_model(controller)
            try:
                loop = linearise.scaled_other_model(model, other)
            except ValueError as exc:
                raise UsageError(f"--controller-spec {controller.source}: {exc}") from None
        self.n = model.nq
        self.function = ca.Function("loop", [sx for _, sx in loop.inputs], [loop.A1, loop.A2])
        self.inertia = ca.Function("M", [model.q], [model.M])
        self._mapped: dict = {}
        self.points = 0
        self.seconds = 0.0

    def evaluate(self, q, dq, kp, kv, mc_scale, nc_scale, counter=None):
        """A1, A2 at N states, shape (N, n, n) each.

        Parameters
        ----------
        q, dq : array_like, shape (N, n)
            Operating points (rad, rad/s); ddq = 0.
        kp, kv : array_like, shape (n,)
        mc_scale : array_like, shape (N, n, n) or (n, n)
        nc_scale : array_like, shape (n,)
        """
        q, dq = np.atleast_2d(q), np.atleast_2d(dq)
        total, n = q.shape
        mc = np.broadcast_to(np.asarray(mc_scale, float), (total, n, n))
        A1 = np.empty((total, n, n))
        A2 = np.empty((total, n, n))
        start = time.perf_counter()
        size = batch_size(total)
        if size not in self._mapped:
            self._mapped[size] = compile_function(self.function, size)[0]
        batched = self._mapped[size]
        gains = [np.tile(np.asarray(v, float).reshape(n, 1), (1, size)) for v in (kp, kv, nc_scale)]
        for begin in range(0, total, size):
            end = min(begin + size, total)
            pad = size - (end - begin)
            qb = np.pad(q[begin:end], ((0, pad), (0, 0)), mode="edge").T
            dqb = np.pad(dq[begin:end], ((0, pad), (0, 0)), mode="edge").T
            # a batch of n x n inputs is their horizontal concatenation
            mcb = np.pad(mc[begin:end], ((0, pad), (0, 0), (0, 0)), mode="edge").transpose(1, 0, 2).reshape(n, -1)
            a1, a2 = batched(qb, dqb, np.zeros((n, size)), gains[0], gains[1], mcb, gains[2])
            A1[begin:end] = np.asarray(a1).reshape(n, size, n).transpose(1, 0, 2)[: end - begin]
            A2[begin:end] = np.asarray(a2).reshape(n, size, n).transpose(1, 0, 2)[: end - begin]
            if counter is not None:
                counter.update(end - begin)
        self.seconds += time.perf_counter() - start
        self.points += total
        return A1, A2


# -- compensation error: sweeps and the point ------------------------------------------


def velocity_box(n: int, bound: float, per_axis: int) -> np.ndarray:
    """Grid of the box |dq_i| <= bound with ``per_axis`` points per axis, shape (per_axis^n, n)."""
    axis = np.linspace(-bound, bound, per_axis)
    return np.array(np.meshgrid(*[axis] * n, indexing="ij")).reshape(n, -1).T


def sweep_configurations(settings: Settings, family: str) -> tuple[np.ndarray, np.ndarray]:
    """(swept angle in deg, joint positions in rad) of one configuration family."""
    j, k = settings.pair
    step = settings.angle_step
    if family == "last_link_horizontal":
        angle = np.arange(HORIZONTAL_SWEEP[0], HORIZONTAL_SWEEP[1] + step / 2, step)
        qj, qk = angle, -angle
    else:
        angle = np.arange(VERTICAL_SWEEP[0], VERTICAL_SWEEP[1] + step / 2, step)
        qj, qk = np.full_like(angle, VERTICAL_HOLD), angle - VERTICAL_HOLD
    q = np.tile(settings.point, (len(angle), 1))
    q[:, j], q[:, k] = np.radians(qj), np.radians(qk)
    return angle, q


@dataclass(frozen=True)
class BoxResult:
    """Worst case over the velocity box at each of several configurations.

    Attributes
    ----------
    radius : numpy.ndarray, shape (m, n)
        max over the box of r_i (1/s).
    max_real : numpy.ndarray, shape (m,)
        max over the box of the largest real part of an eigenvalue of F (1/s).
    eigenvalues : numpy.ndarray, shape (m, box, 2n) complex, or None
        Every eigenvalue, when asked for (memory grows with the sweep).
    """

    radius: np.ndarray
    max_real: np.ndarray
    eigenvalues: np.ndarray | None


def worst_over_box(evaluator: LoopEvaluator, configurations: np.ndarray, settings: Settings,
                   counter=None, keep_eigenvalues: bool = False) -> BoxResult:
    """No compensation (n_C = 0), M_C = M: radii and eigenvalues over the velocity box,
    a batch of configurations at a time so that memory stays bounded."""
    n = evaluator.n
    box = velocity_box(n, settings.velocity_bound, settings.velocity_grid)
    b = len(box)
    per_chunk = max(1, BATCH // b)
    radius, max_real, eigenvalues = [], [], []
    for start in range(0, len(configurations), per_chunk):
        chunk = configurations[start:start + per_chunk]
        m = len(chunk)
        A1, A2 = evaluator.evaluate(np.repeat(chunk, b, axis=0), np.tile(box, (m, 1)), settings.kp, settings.kv,
                                    np.ones((n, n)), np.zeros(n), counter)
        r = gerschgorin.radii(A1, A2, settings.kp, settings.kv, settings.ratio).reshape(m, b, n)
        eig = gerschgorin.eigenvalues(gerschgorin.interleave(A1, A2)).reshape(m, b, 2 * n)
        radius.append(r.max(axis=1))
        max_real.append(eig.real.max(axis=(1, 2)))
        if keep_eigenvalues:
            eigenvalues.append(eig)
    return BoxResult(np.concatenate(radius), np.concatenate(max_real),
                     np.concatenate(eigenvalues) if keep_eigenvalues else None)


# -- inertia error: stability ranges ------------------------------------------------------


def scale_matrix(n: int, entries: tuple, factor) -> np.ndarray:
    """mc_scale with ``factor`` at the (0-based) ``entries``, 1 elsewhere; shape (len(factor), n, n)."""
    factor = np.atleast_1d(np.asarray(factor, float))
    scale = np.ones((len(factor), n, n))
    for i, j in entries:
        scale[:, i, j] = factor
    return scale


@dataclass(frozen=True)
class Thresholds:
    """What the radii are compared with, per block (1/s): |sigma| and beta(B_i)."""

    disk: np.ndarray
    rigorous: np.ndarray

    @staticmethod
    def of(settings: Settings) -> Thresholds:
        blocks = gerschgorin.nominal_blocks(settings.kp, settings.kv)
        return Thresholds(gerschgorin.disk_threshold(settings.kp, settings.kv), gerschgorin.stability_radii(blocks))


def inertia_test(evaluator: LoopEvaluator, settings: Settings, thresholds: Thresholds, entries: tuple,
                 test: str, factor) -> np.ndarray:
    """One of the three tests ("radius", "rigorous", "exact") at the point, per scale factor."""
    n = evaluator.n
    factor = np.atleast_1d(factor)
    q = np.tile(settings.point, (len(factor), 1))
    A1, A2 = evaluator.evaluate(q, np.zeros_like(q), settings.kp, settings.kv,
                                scale_matrix(n, entries, factor), np.ones(n))
    if test == "exact":
        return gerschgorin.eigenvalues(gerschgorin.interleave(A1, A2)).real.max(axis=-1) < -EXACT_MARGIN
    r = gerschgorin.radii(A1, A2, settings.kp, settings.kv, settings.ratio)
    return np.all(r < (thresholds.disk if test == "radius" else thresholds.rigorous), axis=-1)


def scan_offsets() -> np.ndarray:
    fine = np.linspace(0.0, FINE_SPAN, FINE_POINTS + 1)[1:]
    coarse = np.geomspace(FINE_SPAN, SCAN_LIMIT, COARSE_POINTS + 1)[1:]
    return np.concatenate([fine, coarse])


def interval_side(test, direction: float) -> float | None:
    """The first factor 1 + direction * d (d > 0) at which ``test`` fails, bisected; None if
    it holds out to SCAN_LIMIT. ``test`` maps an array of factors to a bool array."""
    offsets = scan_offsets()
    holds = test(1 + direction * offsets)
    failing = np.flatnonzero(~holds)
    if failing.size == 0:
        return None
    k = failing[0]
    good, bad = (offsets[k - 1] if k > 0 else 0.0), offsets[k]
    for _ in range(BISECTION_STEPS):
        middle = (good + bad) / 2
        if test(np.array([1 + direction * middle]))[0]:
            good = middle
        else:
            bad = middle
    return float(1 + direction * (good + bad) / 2)


def stability_ranges(evaluator: LoopEvaluator, settings: Settings, entries: tuple) -> dict:
    """[low, high] of the scale factor for each test (None: unbounded within the scan)."""
    out = {}
    thresholds = Thresholds.of(settings)
    for name in ("radius", "rigorous", "exact"):
        def test(factor, name=name):
            return inertia_test(evaluator, settings, thresholds, entries, name, factor)

        if not test(np.array([1.0]))[0]:
            out[name] = None  # fails with the unscaled controller model already
            continue
        out[name] = [interval_side(test, -1.0), interval_side(test, +1.0)]
    return out


def per_unit_matrices(evaluator: LoopEvaluator, settings: Settings, entries: tuple) -> dict:
    """A1 - G1 and A2 - G2 per unit of (factor - 1): they are linear in the factor when
    Delta n = 0, as the paper writes them; ``linearity`` is the check of that."""
    n = evaluator.n
    q = np.tile(settings.point, (3, 1))
    A1, A2 = evaluator.evaluate(q, np.zeros_like(q), settings.kp, settings.kv,
                                scale_matrix(n, entries, [1.0, 2.0, 0.0]), np.ones(n))
    G1, G2 = -np.diag(settings.kp), -np.diag(settings.kv)
    d1, d2 = A1[1] - G1, A2[1] - G2
    linearity = float(max(np.abs(A1[2] - G1 + d1).max(), np.abs(A2[2] - G2 + d2).max()))
    return {"A1_minus_G1_per_unit": d1.tolist(), "A2_minus_G2_per_unit": d2.tolist(),
            "nominal_A1_minus_G1": (A1[0] - G1).tolist(), "linearity_residual": linearity}


# -- the whole analysis ----------------------------------------------------------------------


def compensation_error(evaluator: LoopEvaluator, settings: Settings, model: str) -> tuple[dict, int, float, float]:
    """n_C = 0: the two sweeps and the point; returns (section, points, seconds, CasADi seconds)."""
    blocks = gerschgorin.nominal_blocks(settings.kp, settings.kv)
    thresholds = Thresholds.of(settings)
    configurations = {f: sweep_configurations(settings, f) for f in ("last_link_horizontal", "second_link_vertical")}
    total = sum(len(q) for _, q in configurations.values()) * settings.velocity_grid ** evaluator.n
    start, casadi_before = time.perf_counter(), evaluator.seconds
    sweeps = {}
    with progress.bar("sweeps", total, unit="pt") as shown:
        results = {family: worst_over_box(evaluator, q, settings, shown) for family, (_, q) in configurations.items()}
    for family, (angle, q) in configurations.items():
        result = results[family]
        sweeps[family] = {
            "angle_deg": angle.tolist(),
            "swept": "q_j (q_j + q_k = 0)" if family == "last_link_horizontal" else "q_j + q_k (q_j = 90 deg)",
            "radius": result.radius.tolist(),
            "max_radius": float(result.radius.max()),
            "max_real_eigenvalue": result.max_real.tolist(),
            "radius_test": bool(np.all(result.radius < thresholds.disk)),
            "rigorous_test": bool(np.all(result.radius < thresholds.rigorous)),
            "exact_test": bool(np.all(result.max_real < -EXACT_MARGIN)),
        }
    seconds, casadi_seconds = time.perf_counter() - start, evaluator.seconds - casadi_before
    at_point = worst_over_box(evaluator, settings.point[None, :], settings, keep_eigenvalues=True)
    eig = at_point.eigenvalues[0].ravel()
    section = {
        "compensation": f"none: n_C = 0 (Delta n = n), M_C = {model}, ddq = 0",
        "velocity_bound": settings.velocity_bound,
        "velocity_grid": settings.velocity_grid,
        "velocity_grid_note": settings.grid_note,
        "sweeps": sweeps,
        "point": {
            "q": settings.point.tolist(),
            "radius": at_point.radius[0].tolist(),
            "max_real_eigenvalue": float(at_point.max_real[0]),
            "eigenvalues": [[z.real, z.imag] for z in eig],
            "all_eigenvalues_in_rigorous_region": bool(np.all(
                gerschgorin.in_rigorous_region(eig, blocks, at_point.radius[0]))),
        },
    }
    return section, total, seconds, casadi_seconds


def inertia_error(evaluator: LoopEvaluator, settings: Settings, compensation: str, alpha_entries: tuple,
                  beta_entries: tuple) -> dict:
    """Delta n = 0 (or the controller spec's N): stability ranges in alpha and beta."""
    section = {
        "point": settings.point.tolist(),
        "compensation": f"{compensation}, dq = 0, ddq = 0",
        "M": np.asarray(evaluator.inertia(settings.point)).tolist(),
    }
    for name, entries in (("alpha", alpha_entries), ("beta", beta_entries)):
        section[name] = {"entries": [[i + 1, j + 1] for i, j in entries],
                         **stability_ranges(evaluator, settings, entries),
                         **per_unit_matrices(evaluator, settings, entries)}
    return section


def _per_minute(points: int, seconds: float) -> float | None:
    return points / seconds * 60 if seconds > 0 else None


def analyse(spec: RobotSpec, settings: Settings, alpha_entries: tuple, beta_entries: tuple,
            controller: RobotSpec | None = None) -> dict:
    """Everything ``ctgen robustness`` reports, as a JSON-ready dict (angles in deg unless
    said, operating points in rad, radii and eigenvalues in 1/s). ``controller``: a second
    spec whose model the controller uses (M_C, N_C before alpha, beta and n_C = 0)."""
    evaluator = LoopEvaluator(spec, controller)
    own = controller is None
    thresholds = Thresholds.of(settings)
    sigma = gerschgorin.nominal_eigenvalues(settings.kp, settings.kv)
    compensation, points, seconds, casadi_seconds = compensation_error(
        evaluator, settings, "M" if own else f"M of {controller.name}")
    inertia = inertia_error(evaluator, settings, "exact: n_C = n (Delta n = 0)" if own else
                            f"n_C = N of {controller.name}", alpha_entries, beta_entries)
    return {
        "robot": spec.name,
        "controller_model": spec.name if own else controller.name,
        "gains": {"kp": settings.kp.tolist(), "kv": settings.kv.tolist(),
                  "G1": (-settings.kp).tolist(), "G2": (-settings.kv).tolist()},
        "ratio": settings.ratio,
        "pair": [settings.pair[0] + 1, settings.pair[1] + 1],
        "nominal_eigenvalues": [[[z.real, z.imag] for z in row] for row in sigma],
        "disk_threshold": thresholds.disk.tolist(),
        "stability_radius": thresholds.rigorous.tolist(),
        "compensation_error": compensation,
        "inertia_error": inertia,
        "throughput": {"points": int(points), "seconds": seconds, "points_per_minute": _per_minute(points, seconds),
                       "linearisation_seconds": casadi_seconds,
                       "linearisation_points_per_minute": _per_minute(points, casadi_seconds)},
    }


# -- settings ---------------------------------------------------------------------------------


def _per_joint(values: list, n: int, option: str) -> np.ndarray:
    if len(values) == 1:
        values = values * n
    if len(values) != n:
        raise UsageError(f"{option}: expected 1 or {n} values, got {len(values)}")
    return np.array(values, dtype=float)


def make_settings(n: int, kp: list, kv: list, point_deg: list | None = None, velocity_bound: float = 1.0,
                  velocity_grid: int = 5, angle_step: float = 1.0, ratio: str = "derived") -> Settings:
    """Checked :class:`Settings` for an arm of ``n`` joints (the options of ``ctgen robustness``).

    Parameters
    ----------
    n : int
    kp, kv : list of float
        One value for every joint or one per joint, > 0 (1/s^2, 1/s).
    point_deg : list of float, optional
        Operating point (deg), one per joint; default q_j = 60, q_k = -60 for the last
        two joints, others 0 (the paper's).
    velocity_bound : float
        Half-width of the velocity box (rad/s), >= 0.
    velocity_grid : int
        Points per axis of the box, >= 2 (ignored when the bound is 0).
    angle_step : float
        Step of the sweeps (deg), > 0.
    ratio : {"derived", "printed"}

    Raises
    ------
    UsageError
        For a value outside these ranges, naming the option.
    """
    if n < 2:
        raise UsageError("robustness needs at least two joints (the sweeps move the last two)")
    kp, kv = _per_joint(kp, n, "--kp"), _per_joint(kv, n, "--kv")
    if np.any(kp <= 0) or np.any(kv <= 0):
        raise UsageError("--kp and --kv must be positive (the paper's G = [-Kp | -Kv])")
    if np.any(kp > MAX_GAIN) or np.any(kv > MAX_GAIN):
        raise UsageError(f"--kp and --kv must be at most {MAX_GAIN:g} (their squares enter the radii)")
    if not (math.isfinite(velocity_bound) and velocity_bound >= 0):
        raise UsageError("--velocity-bound must be a finite number >= 0")
    if velocity_grid < 2 and velocity_bound > 0:
        raise UsageError("--velocity-grid must be at least 2 (the box's vertices)")
    if not (math.isfinite(angle_step) and angle_step > 0):
        raise UsageError("--angle-step must be a positive number of degrees")
    if velocity_bound > MAX_VELOCITY:
        raise UsageError(f"--velocity-bound must be at most {MAX_VELOCITY:g} rad/s")
    grid = velocity_grid if velocity_bound > 0 else 1
    angles = sum(math.floor((high - low) / angle_step) + 1 for low, high in (HORIZONTAL_SWEEP, VERTICAL_SWEEP))
    points = float(angles) * float(grid) ** n
    if points > MAX_POINTS:
        raise UsageError(f"--angle-step {angle_step:g} and --velocity-grid {velocity_grid} ask for {points:.3g} "
                         f"linearisations ({angles} angles x {grid}^{n} velocities); at most {MAX_POINTS:g}: "
                         "take a larger --angle-step or a smaller --velocity-grid")
    grid, grid_note = grid_within_time(n, angles, grid, angle_step)
    if ratio not in gerschgorin.RATIOS:
        raise UsageError(f"--ratio must be one of {', '.join(gerschgorin.RATIOS)}")
    pair = (n - 2, n - 1)
    if point_deg is None:
        point = np.zeros(n)
        point[list(pair)] = np.radians(DEFAULT_POINT)
    else:
        degrees = _per_joint(point_deg, n, "--point")
        if not np.all(np.abs(degrees) <= MAX_ANGLE_DEG):
            raise UsageError(f"--point: every angle must be at most {MAX_ANGLE_DEG:g} deg in magnitude")
        point = np.radians(degrees)
    return Settings(kp, kv, point, float(velocity_bound), grid, float(angle_step), ratio, pair, grid_note)


def sweep_seconds(n: int, points: float) -> float:
    """Estimated time (s) of ``points`` swept linearisations of an n-joint arm
    (LINEARISATION_SECONDS, LINEARISATION_COST_EXPONENT)."""
    return points * LINEARISATION_SECONDS * (n / 3) ** LINEARISATION_COST_EXPONENT


def grid_within_time(n: int, angles: int, grid: int, angle_step: float) -> tuple[int, str]:
    """The velocity grid to sweep: ``grid`` when the sweeps' estimated time
    (:func:`sweep_seconds` of ``angles`` configurations times grid^n velocities) is at most
    MAX_SWEEP_SECONDS, else the largest grid (at least 2) that is, with the one line that
    says so; a grid of 1 (no velocity box) is kept.

    Parameters
    ----------
    n : int
        Joints.
    angles : int
        Configurations of the two sweeps together.
    grid : int
        Points per axis of the velocity box asked for.
    angle_step : float
        The sweeps' step (deg), for the message.

    Returns
    -------
    grid : int
    note : str
        Empty when the grid is kept.

    Raises
    ------
    UsageError
        When even a grid of 2 would take longer: naming --angle-step and the step that fits.
    """
    if grid < 2 or sweep_seconds(n, angles * float(grid) ** n) <= MAX_SWEEP_SECONDS:
        return grid, ""
    fits = grid
    while fits > 2 and sweep_seconds(n, angles * float(fits) ** n) > MAX_SWEEP_SECONDS:
        fits -= 1
    if sweep_seconds(n, angles * 2.0 ** n) > MAX_SWEEP_SECONDS:
        span = sum(high - low for low, high in (HORIZONTAL_SWEEP, VERTICAL_SWEEP))
        budget = MAX_SWEEP_SECONDS / sweep_seconds(n, 2.0 ** n)  # configurations that fit
        raise UsageError(f"--angle-step {angle_step:g} asks for {angles} configurations, each with a velocity grid "
                         f"of at least 2^{n}: {_duration(sweep_seconds(n, angles * 2.0 ** n))} of sweeps; "
                         f"take --angle-step {_round_up(span / max(budget - 2, 1)):g} or more")
    asked, kept = angles * float(grid) ** n, angles * float(fits) ** n
    note = (f"velocity grid scaled down: --velocity-grid {grid} on {n} joints asks for {asked:.3g} linearisations, "
            f"{_duration(sweep_seconds(n, asked))} (more than {MAX_SWEEP_SECONDS:g} s); sweeping {fits}^{n} "
            f"velocities instead ({kept:.3g}, {_duration(sweep_seconds(n, kept))})")
    return fits, note


def _round_up(x: float) -> float:
    """``x`` > 0 rounded up to two significant digits (a step to suggest)."""
    unit = 10.0 ** (math.floor(math.log10(x)) - 1)
    return math.ceil(x / unit) * unit


def _duration(seconds: float) -> str:
    """An estimated duration for a message: ``about 40 s`` or ``about 24 minutes``."""
    return f"about {math.ceil(seconds)} s" if seconds < 120 else f"about {seconds / 60:.0f} minutes"


def default_entries(settings: Settings) -> tuple[tuple, tuple]:
    """The paper's alpha entries (M_C[1,1]) and beta entries (M_C[j,k], M_C[k,j])."""
    j, k = settings.pair
    return ((0, 0),), ((j, k), (k, j))




# -- text -------------------------------------------------------------------------------------


def _interval(value) -> str:
    if value is None:
        return "fails at s = 1 already"
    low, high = value
    return f"{'-inf' if low is None else f'{low:.4f}'} < s < {'inf' if high is None else f'{high:.4f}'}"


def summary(result: dict) -> str:
    """The figures ``ctgen robustness`` prints."""
    comp = result["compensation_error"]
    inertia = result["inertia_error"]
    j, k = result["pair"]
    lines = [
        f"ctgen robustness {result['robot']}: Egeland (1986), kp = {result['gains']['kp']}, "
        f"kv = {result['gains']['kv']}, eq (42) reading {result['ratio']}",
        "nominal block eigenvalues sigma = " + ", ".join(
            f"{complex(*z):.4g}" for z in result["nominal_eigenvalues"][0]) +
        f"; disk test r_i < {result['disk_threshold'][0]:.4g}, rigorous test r_i < "
        f"{result['stability_radius'][0]:.4g} (stability radius of the nominal block)",
        f"compensation error ({comp['compensation']}), worst case over |dq_i| <= {comp['velocity_bound']:g} rad/s "
        f"({comp['velocity_grid']}^n grid):",
    ]
    if comp.get("velocity_grid_note"):
        lines.insert(2, comp["velocity_grid_note"])
    for family, sweep in comp["sweeps"].items():
        radius = np.array(sweep["radius"])
        lines.append(
            f"  {family:<22} {sweep['swept']:<22} {sweep['angle_deg'][0]:g}..{sweep['angle_deg'][-1]:g} deg: "
            f"max r_i = " + ", ".join(f"{v:.3f}" for v in radius.max(axis=0)) +
            f"; max Re(eig F) = {max(sweep['max_real_eigenvalue']):.3f}; tests radius/rigorous/exact: "
            f"{'ok' if sweep['radius_test'] else 'FAIL'}/{'ok' if sweep['rigorous_test'] else 'FAIL'}/"
            f"{'ok' if sweep['exact_test'] else 'FAIL'}")
    point = comp["point"]
    lines.append(f"  at q = {np.round(np.degrees(point['q']), 3).tolist()} deg: r_i = "
                 + ", ".join(f"{v:.3f}" for v in point["radius"])
                 + f", max Re(eig F) = {point['max_real_eigenvalue']:.3f}, every exact eigenvalue in the "
                 f"rigorous region: {'yes' if point['all_eigenvalues_in_rigorous_region'] else 'NO'}")
    lines.append(f"inertia error ({inertia['compensation']}) at q = "
                 f"{np.round(np.degrees(inertia['point']), 3).tolist()} deg, M = " + np.array2string(np.array(inertia["M"]), precision=4, suppress_small=True)
                 .replace("\n", ""))
    for name in ("alpha", "beta"):
        entry = inertia[name]
        where = ", ".join(f"M_C[{i},{jj}]" for i, jj in entry["entries"])
        lines.append(f"  {name} scales {where}:")
        for test in ("radius", "rigorous", "exact"):
            lines.append(f"    {test:<9} {_interval(entry[test])}")
        lines.append("    A1 - G1 per unit of (s - 1): " + np.array2string(
            np.array(entry["A1_minus_G1_per_unit"]), precision=2, suppress_small=True).replace("\n", ""))
        lines.append("    A2 - G2 per unit of (s - 1): " + np.array2string(
            np.array(entry["A2_minus_G2_per_unit"]), precision=2, suppress_small=True).replace("\n", ""))
    t = result["throughput"]
    if t["points_per_minute"]:
        lines.append(f"sweeps: {t['points']} linearisations (A1, A2, radii, eigenvalues of F) in "
                     f"{t['seconds']:.2f} s = {t['points_per_minute']:.3g} points per minute "
                     f"(compiled A1, A2 alone: {t['linearisation_points_per_minute']:.3g} per minute)")
    return "\n".join(lines)
