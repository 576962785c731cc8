"""Robustness, region: real arms under physical parameter uncertainty over an operating region.

The controller keeps the nominal model (parameters p_0), the plant takes perturbed ones
p(theta) (:mod:`ctgen.spec.uncertain`), and the closed loop is linearised along the reference
at operating points x = (q, dq, ddqr) of a region (a joint box, a velocity box, an acceleration
box), as in Egeland (1986) eqs (17)-(22) (:func:`ctgen.codegen.linearise.plant_controller_loop`).
At each point three margins (1/s), each negative when its test holds:

exact
    max Re of the eigenvalues of F (stable when below -EXACT_MARGIN);
radius
    max_i (r_i - |sigma_i|): the inclusion radii of eq (42) against the disks' threshold;
rigorous
    max_i (r_i - beta(B_i)): the radii against the stability radius of the nominal blocks
    (the rigorous region of :mod:`ctgen.robustness.gerschgorin`).

Intervals. A range of one uncertain quantity is two rays from the nominal theta_0, to LO and
to HI; the box of all of them is the rays to its 2^P vertices, theta(t) = theta_0 + t d,
t in [0, 1]. For each ray and method, the first t at which the loop fails at some point of the
region: every Sobol sample is evaluated at t = k / GRID_STEPS, the samples that fail first
are bisected to BISECTION_STEPS halvings, and the worst operating point is then refined by
local optimisation (L-BFGS-B, batched central differences) of the margin at that t over the
region; a refined point that fails earlier is bisected again (up to REFINE_ROUNDS). The
reported point is thus a local maximum of the margin at the boundary, not a sample. A ray
that holds out to t = 1 reports null and, as its worst point, the refined maximum of the
margin at the range's end. The margin is 0 at t = 0 for every point (the loop is then
exactly -Kp, -Kv), so every ray starts stable.

What this is not: a proof over the region. Sampling and local optimisation find the worst
case only to the extent that the worst case has a basin the samples reach; the docs say
how the figures change with --samples. The box's worst case is taken over its vertices.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass

import numpy as np
import sympy as sp
from scipy import optimize
from scipy.stats import qmc

from ctgen.common.errors import UsageError
from ctgen.common.pools import sigint_held
from ctgen.robustness import distributed, gerschgorin, sweep
from ctgen.spec.types import RobotSpec
from ctgen.spec.uncertain import UncertainModel, UncertainRange, resolve

METHODS = ("exact", "radius", "rigorous")
#: As in ctgen.robustness.egeland: LAPACK rounding on matrices of norm ~1e3 is ~1e-12.
EXACT_MARGIN = 1e-9
#: Steps of the scan of each ray before the bisection of the first failing cell.
GRID_STEPS = 16
#: Halvings of t in the bisection: 2^-40 of the range, far below any printed digit.
BISECTION_STEPS = 40
#: Samples refined by local optimisation, and rounds of refine-then-bisect.
REFINE_STARTS = 4
REFINE_ROUNDS = 3
#: L-BFGS-B iterations per start; the margin is only piecewise smooth (eigenvalues cross).
REFINE_ITERATIONS = 40
#: Central-difference step of the refinement, relative to the region's width per coordinate.
REFINE_STEP = 1e-6
#: Linearisations per chunk of a sweep: a few seconds of work, independent of the workers.
CHUNK = 8192
#: Default number of Sobol samples (a power of two keeps the sequence balanced).
DEFAULT_SAMPLES = 1024
#: Most rays of a box: 2^8 vertices.
MAX_BOX_PARAMETERS = 8
#: Default velocity bound without URDF velocity limits (rad/s), Egeland's, and default
#: reference-acceleration bound (rad/s^2).
DEFAULT_VELOCITY = 1.0
DEFAULT_ACCELERATION = 1.0


@dataclass(frozen=True)
class Region:
    """The operating region: boxes of q (rad), dq (rad/s) and ddqr (rad/s^2), each (n,)."""

    q_low: np.ndarray
    q_high: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    @property
    def n(self) -> int:
        return len(self.q_low)

    @property
    def lower(self) -> np.ndarray:
        return np.concatenate([self.q_low, -self.velocity, -self.acceleration])

    @property
    def upper(self) -> np.ndarray:
        return np.concatenate([self.q_high, self.velocity, self.acceleration])

    def sample(self, count: int, seed: int) -> np.ndarray:
        """``count`` points of a scrambled Sobol sequence in the region, shape (count, 3n)."""
        with sigint_held():  # scipy's first Sobol reads its direction numbers and swallows a Ctrl-C there
            unit = qmc.Sobol(d=3 * self.n, scramble=True, seed=seed).random(count)
        return qmc.scale(unit, self.lower, self.upper) if np.all(self.upper > self.lower) else \
            self.lower + unit * (self.upper - self.lower)

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = self.n
        return x[..., :n], x[..., n:2 * n], x[..., 2 * n:]

    def describe(self) -> dict:
        return {"q_low": self.q_low.tolist(), "q_high": self.q_high.tolist(),
                "velocity_bound": self.velocity.tolist(), "acceleration_bound": self.acceleration.tolist()}


def _per_joint(values, n: int, option: str) -> np.ndarray:
    values = list(values)
    if len(values) == 1:
        values = values * n
    if len(values) != n:
        raise UsageError(f"{option}: expected 1 or {n} values, got {len(values)}")
    out = np.array(values, float)
    if np.any(out < 0) or not np.all(np.isfinite(out)):
        raise UsageError(f"{option}: every bound must be a finite number >= 0")
    return out


def make_region(spec: RobotSpec, boxes: dict | None = None, velocity: list | None = None,
                acceleration: list | None = None) -> Region:
    """The region of ``spec``: each joint's [lower, upper] limits (else [-pi, pi]) unless
    ``boxes`` (joint name or ``q<i>`` -> (lo, hi)) says otherwise; velocities within
    ``velocity`` (one or per joint; default the spec's velocity limits, else
    DEFAULT_VELOCITY); reference accelerations within ``acceleration`` (default
    DEFAULT_ACCELERATION).

    Raises
    ------
    UsageError
        For an unknown joint, an empty box or a bound that is negative or not finite.
    """
    n = spec.nq
    low = np.array([j.lower if j.lower is not None and j.upper is not None else -math.pi for j in spec.joints])
    high = np.array([j.upper if j.lower is not None and j.upper is not None else math.pi for j in spec.joints])
    for name, (lo, hi) in (boxes or {}).items():
        index = next((i for i, j in enumerate(spec.joints) if name in (j.name, f"q{i + 1}")), None)
        if index is None:
            raise UsageError(f"--region: no joint named {name!r} (joints: "
                             f"{', '.join(j.name for j in spec.joints)}, or q1..q{n})")
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise UsageError(f"--region {name}={lo:g}:{hi:g}: need finite LO <= HI")
        low[index], high[index] = lo, hi
    if velocity is None:
        limits = [j.velocity for j in spec.joints]
        velocity = limits if all(v is not None for v in limits) else [DEFAULT_VELOCITY]
    return Region(low, high, _per_joint(velocity, n, "--velocity-bound"),
                  _per_joint([DEFAULT_ACCELERATION] if acceleration is None else acceleration, n,
                             "--acceleration-bound"))


@dataclass(frozen=True)
class Loop:
    """The constants of every evaluation: gains, the controller's p_0, the thresholds."""

    kp: np.ndarray
    kv: np.ndarray
    pc: np.ndarray
    disk: np.ndarray
    rigorous: np.ndarray
    ratio: str

    @staticmethod
    def of(kp, kv, pc, ratio: str = "derived") -> Loop:
        kp, kv = np.asarray(kp, float), np.asarray(kv, float)
        return Loop(kp, kv, np.asarray(pc, float), gerschgorin.disk_threshold(kp, kv),
                    gerschgorin.stability_radii(gerschgorin.nominal_blocks(kp, kv)), ratio)


def margins(evaluator, loop: Loop, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The three margins (METHODS order) at points x (N, 3n) with plant parameters p (N, n_p),
    shape (N, 3) (1/s)."""
    n = evaluator.n
    A1, A2 = evaluator(x[:, :n], x[:, n:2 * n], x[:, 2 * n:], p, loop.kp, loop.kv, loop.pc)
    # a plant whose M(q) is singular (planar2 without its first mass, stretched out) has no
    # linearisation there: its rows are NaN, for the caller to name (Analysis.checked)
    finite = np.isfinite(A1).all(axis=(-2, -1)) & np.isfinite(A2).all(axis=(-2, -1))
    out = np.full((len(x), 3), np.nan)
    A1, A2 = A1[finite], A2[finite]
    exact = gerschgorin.eigenvalues(gerschgorin.interleave(A1, A2)).real.max(axis=-1, initial=-np.inf)
    r = gerschgorin.radii(A1, A2, loop.kp, loop.kv, loop.ratio)
    out[finite] = np.stack([exact, (r - loop.disk).max(axis=-1, initial=-np.inf),
                            (r - loop.rigorous).max(axis=-1, initial=-np.inf)], axis=-1)
    return out


def thresholds() -> np.ndarray:
    """A margin at or above its threshold fails its test, METHODS order."""
    return np.array([-EXACT_MARGIN, 0.0, 0.0])


def chunk_margins(evaluator, chunk) -> np.ndarray:
    """A sweep task (ctgen.robustness.distributed): margins of one chunk (loop, x, p)."""
    loop, x, p = chunk
    return margins(evaluator, loop, x, p)


class Analysis:
    """One region analysis: the library, the runner and the counters.

    Parameters
    ----------
    model : UncertainModel
    loop : Loop
    region : Region
    runner : ctgen.robustness.distributed.Runner
        Runs the sweeps (its library is ``model.spec``'s).
    chunk : int
        Linearisations per chunk of a sweep (each point is computed on its own, so the
        results do not depend on it).
    """

    def __init__(self, model: UncertainModel, loop: Loop, region: Region, runner: distributed.Runner,
                 chunk: int = CHUNK):
        self.model, self.loop, self.region, self.runner, self.chunk = model, loop, region, runner, chunk
        self.local = sweep.load(runner.image)
        self.points = 0
        self.sweep_points = 0
        self.sweep_seconds = 0.0

    # -- evaluation ------------------------------------------------------------------

    def evaluate(self, x: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Margins (N, 3): in this process for a batch of at most one chunk (refinement,
        most bisections), else on the runner."""
        if len(x) > self.chunk:
            return self.sweep(x, theta, "bisection", counted=False)
        self.points += len(x)
        return self.checked(margins(self.local, self.loop, x, self.model.plant_parameters(theta)), x, theta)

    def checked(self, m: np.ndarray, x: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """``m``, the margins at (x, theta), or a UsageError naming the first plant in the box
        whose loop has no linearisation (a singular M(q), numbers out of range)."""
        bad = np.flatnonzero(np.isnan(m).any(axis=1))
        if bad.size == 0:
            return m
        k, n = bad[0], self.local.n
        at = theta[k] if np.ndim(theta) == 2 else theta
        values = ", ".join(f"{name} = {value:g}" for name, value in zip(self.model.names, at))
        q = ", ".join(f"{v:.4g}" for v in x[k, :n])
        raise UsageError(f"--uncertain: with {values} the plant's linearised loop is not finite at q = [{q}] "
                         "(its M(q) is singular there, or its numbers out of range): the box must hold arms only")

    def sweep(self, x: np.ndarray, theta: np.ndarray, label: str, counted: bool = True) -> np.ndarray:
        """Margins (N, 3) in chunks on the runner; ``counted`` in the sweep's throughput."""
        start = time.perf_counter()
        p = self.model.plant_parameters(theta)
        size = self.chunk
        chunks = [(self.loop, x[i:i + size], p[i:i + size]) for i in range(0, len(x), size)]
        out = np.concatenate(self.runner.map(chunk_margins, chunks, label)) if chunks else np.empty((0, 3))
        out = self.checked(out, x, theta)
        if counted:
            self.sweep_seconds += time.perf_counter() - start
            self.sweep_points += len(x)
        self.points += len(x)
        return out

    # -- one ray -----------------------------------------------------------------------

    def first_failure(self, x: np.ndarray, direction: np.ndarray, method: int, upper: np.ndarray) -> np.ndarray:
        """Per point, the first grid t in (0, upper] at which ``method`` fails, bisected;
        ``inf`` where it holds on the whole grid. x (N, 3n), upper (N,)."""
        steps = np.arange(1, GRID_STEPS + 1) / GRID_STEPS
        t = steps[None, :] * upper[:, None]
        m = self.evaluate(np.repeat(x, GRID_STEPS, axis=0),
                          self.model.nominal + t.reshape(-1, 1) * direction)[:, method].reshape(len(x), GRID_STEPS)
        return self._bisect_first(x, direction, method, t, m >= thresholds()[method])

    def _bisect_first(self, x, direction, method, t, failing) -> np.ndarray:
        """Bisect each point's first failing grid cell of t (N, K) (failing (N, K))."""
        found = np.full(len(x), np.inf)
        rows = np.flatnonzero(failing.any(axis=1))
        if rows.size == 0:
            return found
        k = failing[rows].argmax(axis=1)
        bad = t[rows, k]
        good = np.where(k > 0, t[rows, np.maximum(k - 1, 0)], 0.0)
        for _ in range(BISECTION_STEPS):
            middle = (good + bad) / 2
            fails = self.evaluate(x[rows], self.model.nominal + middle[:, None] * direction)[:, method] \
                >= thresholds()[method]
            bad = np.where(fails, middle, bad)
            good = np.where(fails, good, middle)
        found[rows] = bad
        return found

    def refine(self, starts: np.ndarray, theta: np.ndarray, method: int) -> tuple[np.ndarray, float]:
        """The best local maximum of the margin at ``theta`` over the region from each start."""
        lower, upper = self.region.lower, self.region.upper
        step = REFINE_STEP * np.maximum(upper - lower, 1e-12)
        d = len(lower)

        def value_and_gradient(x):
            probes = np.vstack([x, np.clip(x + np.diag(step), lower, upper), np.clip(x - np.diag(step), lower, upper)])
            m = self.evaluate(probes, np.tile(theta, (len(probes), 1)))[:, method]
            width = probes[1:d + 1] - probes[d + 1:]
            gradient = np.divide(m[1:d + 1] - m[d + 1:], np.diag(width), out=np.zeros(d),
                                 where=np.diag(width) > 0)
            return -m[0], -gradient

        best_x, best = None, -np.inf
        for x0 in starts:
            result = optimize.minimize(value_and_gradient, x0, jac=True, method="L-BFGS-B",
                                       bounds=list(zip(lower, upper)), options={"maxiter": REFINE_ITERATIONS})
            value = -float(result.fun)
            start_value = -value_and_gradient(x0)[0]
            x, value = (result.x, value) if value >= start_value else (x0, start_value)
            if value > best:
                best_x, best = x, value
        return best_x, best

    def ray(self, samples: np.ndarray, grid: np.ndarray, direction: np.ndarray, method: int) -> dict:
        """First failure along one ray for one method: t (or None), worst point, its margin.

        ``grid`` is the sweep's margins at the samples, shape (N, GRID_STEPS) for this ray
        and method.
        """
        threshold = thresholds()[method]
        steps = np.arange(1, GRID_STEPS + 1) / GRID_STEPS
        failing = grid >= threshold
        if failing.any():
            first = failing.argmax(axis=1)
            first = np.where(failing.any(axis=1), first, GRID_STEPS)
            cell = first.min()
            candidates = np.flatnonzero(first == cell)
            t_grid = np.tile(steps, (len(candidates), 1))
            crossing = self._bisect_first(samples[candidates], direction, method, t_grid, failing[candidates])
            order = np.argsort(crossing, kind="stable")
            t_star = float(crossing[order[0]])
            worst = samples[candidates[order[0]]]
            starts = samples[candidates[order[:REFINE_STARTS]]]
        else:
            t_star, worst = 1.0, samples[np.argmax(grid[:, -1])]
            starts = samples[np.argsort(-grid[:, -1], kind="stable")[:REFINE_STARTS]]
        bounded = failing.any()
        for _ in range(REFINE_ROUNDS):
            theta = self.model.nominal + t_star * direction
            x, value = self.refine(starts, theta, method)
            if value < threshold:
                if not bounded:
                    worst = x
                break
            # the refined point fails at t_star: its own first failure is earlier
            t_new = float(self.first_failure(x[None, :], direction, method, np.array([t_star]))[0])
            if not math.isfinite(t_new) or t_new >= t_star:
                worst = x
                break
            t_star, worst, bounded = t_new, x, True
            starts = x[None, :]
        theta = self.model.nominal + t_star * direction
        margin = float(self.evaluate(worst[None, :], theta[None, :])[0, method])
        return {"t": t_star if bounded else None, "worst": worst, "theta": theta, "margin": margin}


def _point(region: Region, x: np.ndarray) -> dict:
    q, dq, ddq = region.split(np.asarray(x))
    return {"q": q.tolist(), "dq": dq.tolist(), "ddqr": ddq.tolist()}


def rays_of(model: UncertainModel, which: list[int]) -> list[tuple[str, np.ndarray]]:
    """(label, direction in theta) of the rays of the quantities ``which``: both ends for
    one quantity, every vertex of their box for several; zero directions left out."""
    nominal = model.nominal
    ends = [(model.uncertain[k].low, model.uncertain[k].high) for k in which]
    rays = []
    for corner in itertools.product(*[(0, 1) for _ in which]):
        direction = np.zeros(len(nominal))
        for k, side, (low, high) in zip(which, corner, ends):
            direction[k] = (high if side else low) - nominal[k]
        if np.any(direction != 0):
            rays.append(("".join("+" if s else "-" for s in corner), direction))
    return rays


def analyse_rays(analysis: Analysis, samples: np.ndarray, rays: list, label: str) -> dict:
    """Every method along every ray: {method: [ray result, ...]} (rays in order)."""
    steps = np.arange(1, GRID_STEPS + 1) / GRID_STEPS
    count = len(samples)
    x = np.tile(np.repeat(samples, GRID_STEPS, axis=0), (len(rays), 1))
    theta = np.concatenate([analysis.model.nominal + np.tile(steps, count)[:, None] * d for _, d in rays])
    grid = analysis.sweep(x, theta, label).reshape(len(rays), count, GRID_STEPS, len(METHODS))
    return {method: [analysis.ray(samples, grid[r, :, :, m], d, m) for r, (_, d) in enumerate(rays)]
            for m, method in enumerate(METHODS)}


def _method_entry(region: Region, model: UncertainModel, which: list, rays: list, results: list) -> dict:
    """The JSON of one method for one quantity or the box (module docstring)."""
    finite = [r for r in results if r["t"] is not None]
    t_box = min((r["t"] for r in finite), default=None)
    decisive = min(finite, key=lambda r: r["t"]) if finite else max(results, key=lambda r: r["margin"])
    entry = {"worst_point": _point(region, decisive["worst"]), "margin_at_worst_point": decisive["margin"],
             "parameters_at_worst_point": {model.uncertain[k].name: float(decisive["theta"][k]) for k in which}}
    intervals, to_end = {}, {}
    for k in which:
        u = model.uncertain[k]
        if len(which) == 1:
            sides = {("-" if d[k] < 0 else "+"): r["t"] for (_, d), r in zip(rays, results)}
            low, high = sides.get("-"), sides.get("+")
        else:
            low = high = t_box
        # a side that holds out to the range's end is that end, flagged
        intervals[u.name] = [u.nominal + (1.0 if low is None else low) * (u.low - u.nominal),
                             u.nominal + (1.0 if high is None else high) * (u.high - u.nominal)]
        to_end[u.name] = [low is None, high is None]
    if len(which) == 1:
        entry["interval"] = intervals[model.uncertain[which[0]].name]
        entry["holds_to_range_end"] = to_end[model.uncertain[which[0]].name]
    else:
        entry["scale"] = 1.0 if t_box is None else t_box
        entry["holds_at_every_vertex"] = t_box is None
        entry["intervals"] = intervals
        entry["holds_to_range_end"] = to_end
    return entry


#: Points per axis of a workspace slice and along a parameter range (``--plot``).
SLICE_POINTS = 41
PARAMETER_POINTS = 61


#: The slice of ``--plot`` is drawn this fraction of the exact end's distance from the
#: nominal value past the end.
SLICE_BEYOND = 0.2


def figure_data(analysis: Analysis, out: dict) -> dict:
    """What ``--plot`` draws, per uncertain quantity: the three margins against its value at
    its exact worst point, and the exact margin a little past the interval's end over the
    slice of the two joints it is most sensitive to there (the other coordinates at the worst
    point)."""
    region, model = analysis.region, analysis.model
    n, data = region.n, {}
    for index, u in enumerate(model.uncertain):
        entry = out["uncertain"][u.name]["exact"]
        worst = np.concatenate([entry["worst_point"][key] for key in ("q", "dq", "ddqr")])
        # past the exact end (by SLICE_BEYOND of its distance from the nominal value, within the
        # range), so that the slice shows the unstable region and its zero contour: at the end
        # itself it is one point
        bound = min(entry["interval"][1] + SLICE_BEYOND * (entry["interval"][1] - model.nominal[index]), u.high)
        at = model.nominal.copy()
        at[index] = bound
        # the slice of the two joints the margin is most sensitive to at the worst point
        step = REFINE_STEP * 1e3 * np.maximum(region.q_high - region.q_low, 1e-12)
        probes = np.tile(worst, (2 * n, 1))
        probes[np.arange(n), np.arange(n)] += step
        probes[n + np.arange(n), np.arange(n)] -= step
        sensitivity = np.abs(np.diff(analysis.evaluate(probes, np.tile(at, (2 * n, 1)))[:, 0]
                                     .reshape(2, n), axis=0)[0])
        j, k = (int(i) for i in np.sort(np.argsort(-sensitivity, kind="stable")[:2]))
        values = np.linspace(u.low, u.high, PARAMETER_POINTS)
        theta = np.tile(model.nominal, (len(values), 1))
        theta[:, index] = values
        along = analysis.evaluate(np.tile(worst, (len(values), 1)), theta)
        qj = np.linspace(region.q_low[j], region.q_high[j], SLICE_POINTS)
        qk = np.linspace(region.q_low[k], region.q_high[k], SLICE_POINTS)
        grid = np.tile(worst, (SLICE_POINTS * SLICE_POINTS, 1))
        grid[:, j] = np.repeat(qj, SLICE_POINTS)
        grid[:, k] = np.tile(qk, SLICE_POINTS)
        slice_margin = analysis.evaluate(grid, np.tile(at, (len(grid), 1)))[:, 0].reshape(SLICE_POINTS, SLICE_POINTS)
        data[u.name] = {"values": values.tolist(), "margins": {m: along[:, i].tolist() for i, m in enumerate(METHODS)},
                        "slice": {"joints": [j + 1, k + 1], "q_j": qj.tolist(), "q_k": qk.tolist(), "value": bound,
                                  "exact_margin": slice_margin.tolist()}}
    return data


def analyse(model: UncertainModel, loop: Loop, region: Region, samples: int, seed: int,
            runner: distributed.Runner, figures: bool = False, chunk: int = CHUNK) -> dict:
    """Every uncertain quantity alone and, with several, their box; JSON-ready.

    Returns
    -------
    dict
        ``uncertain.<NAME>.{exact,radius,rigorous}.{interval, worst_point, ...}``,
        ``box.{exact,radius,rigorous}.{scale, intervals, worst_point}`` (several names),
        the region, the gains, the sample count and the throughput.
    """
    analysis = Analysis(model, loop, region, runner, chunk)
    return analyse_points(analysis, region.sample(samples, seed), figures, {"samples": samples, "seed": seed})


def analyse_points(analysis: Analysis, x: np.ndarray, figures: bool, described: dict) -> dict:
    """:func:`analyse` at the operating points ``x`` (N, 3n) (Sobol samples of the region, or
    a reference's samples: ctgen.robustness.certificate); ``described`` (how the points were
    made) is copied into the result after the region."""
    model, loop, region, runner = analysis.model, analysis.loop, analysis.region, analysis.runner
    if len(model.uncertain) > MAX_BOX_PARAMETERS:
        raise UsageError(f"--uncertain: at most {MAX_BOX_PARAMETERS} quantities (the box has 2^P vertices)")
    start = time.perf_counter()
    out = {"uncertain": {}}
    for k, u in enumerate(model.uncertain):
        rays = rays_of(model, [k])
        results = analyse_rays(analysis, x, rays, u.name) if rays else {m: [] for m in METHODS}
        entry = {"unit": u.unit, "nominal": u.nominal, "range": [u.low, u.high]}
        for method in METHODS:
            entry[method] = _method_entry(region, model, [k], rays, results[method]) if rays else \
                {"interval": [u.low, u.high], "holds_to_range_end": [True, True], "worst_point": None}
        out["uncertain"][u.name] = entry
    if len(model.uncertain) > 1:
        which = list(range(len(model.uncertain)))
        rays = rays_of(model, which)
        results = analyse_rays(analysis, x, rays, "box")
        out["box"] = {method: _method_entry(region, model, which, rays, results[method]) for method in METHODS}
    if figures:
        out["figures"] = figure_data(analysis, out)
    seconds = time.perf_counter() - start
    out.update({
        "robot": model.spec.name,
        "gains": {"kp": loop.kp.tolist(), "kv": loop.kv.tolist()},
        "ratio": loop.ratio,
        "disk_threshold": loop.disk.tolist(),
        "stability_radius": loop.rigorous.tolist(),
        "region": region.describe(),
        **described,
        "cluster": runner.cluster.label,
        "throughput": {"linearisations": analysis.points, "seconds": seconds,
                       "sweep_linearisations": analysis.sweep_points, "sweep_seconds": analysis.sweep_seconds,
                       "sweep_per_minute": analysis.sweep_points / analysis.sweep_seconds * 60
                       if analysis.sweep_seconds > 0 else None},
    })
    return out


# -- defaults and text -----------------------------------------------------------------------


def moving_mass(spec: RobotSpec) -> float:
    """The sum of the moving bodies' masses (kg): the default payload range's end."""
    return float(sum(sp.sympify(j.mass).xreplace(spec.parameter_values) for j in spec.joints))


def _fmt(values, digits: int = 3) -> str:
    return "[" + ", ".join(f"{v:.{digits}f}" for v in values) + "]"


def _point_text(point: dict) -> str:
    return f"q = {_fmt(point['q'])} rad, dq = {_fmt(point['dq'])} rad/s, ddqr = {_fmt(point['ddqr'])} rad/s^2"


#: What the three intervals of the summary mean, printed with them (docs/robustness.md).
READING = (
    "reading: each interval is where the loop passed its test at every operating point searched (the samples, "
    "worst points refined), a search, not a proof;",
    "  exact: every eigenvalue of the frozen-time linearisation F (the closed loop linearised about the "
    "reference, controller nominal, plant perturbed) in the open left half-plane: act on this one, with a margin;",
    "  radius, rigorous: sufficient bounds (Egeland's eq (42) as the paper reads it, and its proven version), "
    "narrower: where they hold the exact test holds too;",
    "  none speaks for the nonlinear loop between or beyond the points: --monte-carlo K simulates it, "
    "--trajectory csv certifies one reference.",
)


def _side(value: float, holds: bool) -> str:
    return f"{value:g} (range end)" if holds else f"{value:.6g}"


def summary(result: dict) -> str:
    """The figures ``ctgen robustness`` prints for a real arm."""
    region, t = result["region"], result["throughput"]
    lines = [
        (f"ctgen robustness {result['robot']}: plant parameters perturbed, controller nominal; kp = "
         f"{result['gains']['kp']}, kv = {result['gains']['kv']}"),
        (f"tests: exact max Re(eig F) < 0; radius r_i < {result['disk_threshold'][0]:.4g}; rigorous r_i < "
         f"{result['stability_radius'][0]:.4g} (eq (42) reading {result['ratio']})"),
        result["trajectory"]["summary"] if "trajectory" in result else
        (f"region: q in {_fmt(region['q_low'], 2)}..{_fmt(region['q_high'], 2)} rad, |dq| <= "
         f"{_fmt(region['velocity_bound'], 2)} rad/s, |ddqr| <= {_fmt(region['acceleration_bound'], 2)} rad/s^2; "
         f"{result['samples']} Sobol samples (seed {result['seed']}), worst points refined by L-BFGS-B"),
    ]
    for name, entry in result["uncertain"].items():
        unit = f" {entry['unit']}" if entry["unit"] else ""
        low, high = entry["range"]
        lines.append(f"{name} ({entry['unit'] or 'spec units'}), nominal {entry['nominal']:g}, "
                     f"range {low:g}..{high:g}:")
        for method in METHODS:
            m = entry[method]
            (lo, hi), (lo_end, hi_end) = m["interval"], m["holds_to_range_end"]
            lines.append(f"  {method:<9} stable for {_side(lo, lo_end)} .. {_side(hi, hi_end)}{unit}")
            if m["worst_point"] is not None:
                lines.append(f"            worst at {_point_text(m['worst_point'])}")
    if "box" in result:
        lines.append("box of all (theta_0 + s (vertex - theta_0) for every vertex, s in [0, 1]):")
        for method in METHODS:
            m = result["box"][method]
            scale = "every vertex (s = 1)" if m["holds_at_every_vertex"] else f"s < {m['scale']:.6g}"
            ends = m["holds_to_range_end"]
            parts = ", ".join(f"{k} {_side(a, ends[k][0])}..{_side(b, ends[k][1])}"
                              for k, (a, b) in m["intervals"].items())
            lines.append(f"  {method:<9} stable for {scale}: {parts}")
            lines.append(f"            worst at {_point_text(m['worst_point'])}, " + ", ".join(
                f"{k} = {v:.6g}" for k, v in m["parameters_at_worst_point"].items()))
    lines.extend(READING)
    if "certificate" in result:  # ctgen.robustness.certificate, along a reference trajectory
        lines.extend(result["certificate"]["summary"])
    if "monte_carlo" in result:
        lines.extend(result["monte_carlo"]["summary"])
    if t["sweep_per_minute"]:
        lines.append(f"sweeps: {t['sweep_linearisations']} linearisations (A1, A2, eigenvalues, radii) in "
                     f"{t['sweep_seconds']:.2f} s = {t['sweep_per_minute']:.3g} per minute on {result['cluster']}; "
                     f"{t['linearisations']} in all in {t['seconds']:.2f} s")
    return "\n".join(lines)


# -- the whole study -------------------------------------------------------------------------


@dataclass(frozen=True)
class Study:
    """A finished region analysis and what it was made of (for ``--monte-carlo``)."""

    result: dict
    model: UncertainModel
    loop: Loop
    region: Region


def uncertain_model(spec: RobotSpec, ranges: list) -> UncertainModel:
    """The uncertain quantities resolved against ``spec``; without ``ranges``, ``payload.mass``
    from 0 to the arm's moving mass (a chain only: UsageError for explicit dynamics)."""
    if not ranges:
        if spec.explicit is not None:
            raise UsageError(f"{spec.source} gives its dynamics explicitly: name its uncertain parameters with "
                             "--uncertain NAME=LO:HI")
        ranges = [UncertainRange("payload.mass", 0.0, round(moving_mass(spec), 6))]
    return resolve(spec, ranges)


def study(spec: RobotSpec, ranges: list, kp, kv, ratio: str = "derived", boxes: dict | None = None,
          velocity: list | None = None, acceleration: list | None = None, samples: int = DEFAULT_SAMPLES,
          seed: int = 1, cluster: distributed.Cluster | None = None, figures: bool = False) -> Study:
    """Resolve the uncertain quantities, build the library, run :func:`analyse` (the
    ``ctgen robustness`` region analysis).

    Parameters
    ----------
    spec : RobotSpec
    ranges : list of ctgen.spec.uncertain.UncertainRange
        Empty: ``payload.mass`` from 0 to the arm's moving mass (a chain only).
    kp, kv : array_like, shape (n,)
        Positive gains (1/s^2, 1/s).
    ratio : {"derived", "printed"}
    boxes, velocity, acceleration
        The region (:func:`make_region`).
    samples, seed : int
    cluster : ctgen.robustness.distributed.Cluster, optional
        Where the sweeps run (default: this process's threads).
    figures : bool
        Also compute what ``--plot`` draws.
    """
    model = uncertain_model(spec, ranges)
    loop = Loop.of(kp, kv, model.nominal_p, ratio)
    box = make_region(model.spec, boxes, velocity, acceleration)
    with distributed.Runner(sweep.analysis_library(model.spec), cluster or distributed.Cluster()) as runner:
        result = analyse(model, loop, box, samples, seed, runner, figures)
    return Study(result, model, loop, box)
