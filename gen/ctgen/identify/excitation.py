"""Identify, excitation: an exciting trajectory for identification (``ctgen excite``).

A finite Fourier series per joint (Swevers, Ganseman, Tukel, De Schutter and Van Brussel
1997), period T, fundamental w = 2 pi / T, K harmonics:

    q_i(t)   = q0_i + sum_k a_ik / (w k) sin(w k t) - b_ik / (w k) cos(w k t)
    dq_i(t)  = sum_k a_ik cos(w k t) + b_ik sin(w k t)
    ddq_i(t) = sum_k w k (b_ik cos(w k t) - a_ik sin(w k t))

It is periodic, and it starts and ends at rest because a_i1 and b_i1 are eliminated:
a_i1 = -sum_(k>1) a_ik makes dq(0) = 0 and b_i1 = -sum_(k>1) k b_ik makes ddq(0) = 0; q0
puts q(0) at the middle of the joint's range. Positions, velocities and accelerations are
linear in the remaining coefficients, so the limits, checked on a grid of GRID_POINTS
instants per period, are linear inequalities; scipy's SLSQP minimises the condition
number of the base regressor stacked over the grid (its logarithm; compiled Y_b, as in
:mod:`ctgen.identify.identification`) from a seeded feasible start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize

from ctgen.build.host import compile_function
from ctgen.common import progress
from ctgen.common.errors import UsageError
from ctgen.dynamics.base_parameters import base_parameters, numeric_base_regressor
from ctgen.dynamics.chain import chain_from_spec
from ctgen.spec.types import RobotSpec

#: Instants per period where the limits hold and the condition number is taken.
GRID_POINTS = 100
#: Joint ranges are used up to this fraction (a margin for the tracking error).
RANGE_MARGIN = 0.9
#: Defaults where the spec states no limit: half-range (rad or m), speed, acceleration.
DEFAULT_Q_MAX = 1.5
DEFAULT_DQ_MAX = 2.0
DEFAULT_DDQ_MAX = 5.0
#: Most harmonics per joint: the optimiser has 2 n K unknowns and a dense Jacobian of its
#: constraints on GRID_POINTS instants; 50 is far beyond what identification needs (5).
MAX_HARMONICS = 50
#: Largest CSV written (MB), as simulate's log: the rows are made in memory first.
MAX_CSV_MB = 500.0
#: Characters per number of the CSV (round-trip repr and a comma), for its size.
CSV_NUMBER_CHARS = 24


@dataclass(frozen=True)
class Settings:
    """``ctgen excite``'s options.

    Attributes
    ----------
    harmonics : int
    period : float
        s.
    q_max, dq_max, ddq_max : float or None
        Half-range about the middle of the joint range (rad or m), speed and acceleration
        bounds; None: the URDF's limits where it has them, else the defaults above.
    iterations : int
        SLSQP iterations at the most.
    seed : int
    """

    harmonics: int = 5
    period: float = 10.0
    q_max: float | None = None
    dq_max: float | None = None
    ddq_max: float | None = None
    iterations: int = 60
    seed: int = 1


@dataclass(frozen=True)
class Excitation:
    """An optimised trajectory: coefficients a, b (n, K), q0 (n,), period, condition number."""

    a: np.ndarray
    b: np.ndarray
    q0: np.ndarray
    period: float
    condition_number: float
    start_condition_number: float

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, dq, ddq at the instants ``t``, each shape (len(t), n)."""
        w = 2 * np.pi / self.period
        k = np.arange(1, self.a.shape[1] + 1)
        phase = w * np.outer(t, k)  # (T, K)
        sin, cos = np.sin(phase), np.cos(phase)
        q = self.q0 + sin @ (self.a / (w * k)).T - cos @ (self.b / (w * k)).T
        dq = cos @ self.a.T + sin @ self.b.T
        ddq = cos @ (w * k * self.b).T - sin @ (w * k * self.a).T
        return q, dq, ddq


def bounds(spec: RobotSpec, settings: Settings) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(lower, upper) positions, speed and acceleration bounds per joint."""
    lower, upper, speed = [], [], []
    for joint in spec.joints:
        if joint.lower is not None and joint.upper is not None and joint.upper > joint.lower:
            middle, half = (joint.lower + joint.upper) / 2, RANGE_MARGIN * (joint.upper - joint.lower) / 2
        else:
            middle, half = 0.0, DEFAULT_Q_MAX
        if settings.q_max is not None:
            half = min(half, settings.q_max) if joint.lower is not None else settings.q_max
        lower.append(middle - half)
        upper.append(middle + half)
        limit = joint.velocity if joint.velocity else DEFAULT_DQ_MAX
        speed.append(min(limit, settings.dq_max) if settings.dq_max is not None else limit)
    acceleration = settings.ddq_max if settings.ddq_max is not None else DEFAULT_DDQ_MAX
    n = spec.nq
    return np.array(lower), np.array(upper), np.array(speed), np.full(n, acceleration)


def _basis(harmonics: int, period: float, t: np.ndarray):
    """Linear maps from the free coefficients of one joint (a_2..a_K, b_2..b_K) to q - q0,
    dq and ddq at ``t``, with a_1 and b_1 eliminated (module docstring); and to q0 - middle."""
    w = 2 * np.pi / period
    k = np.arange(1, harmonics + 1)
    # full coefficients from the free ones: a = E_a x_a, b = E_b x_b
    E_a = np.vstack([-np.ones(harmonics - 1), np.eye(harmonics - 1)])
    E_b = np.vstack([-k[1:].astype(float), np.eye(harmonics - 1)])
    phase = w * np.outer(t, k)
    sin, cos = np.sin(phase), np.cos(phase)
    position = np.hstack([(sin / (w * k)) @ E_a, (-cos / (w * k)) @ E_b])
    velocity = np.hstack([cos @ E_a, sin @ E_b])
    acceleration = np.hstack([(-sin * w * k) @ E_a, (cos * w * k) @ E_b])
    # q(0) = middle: q0 = middle + sum_k b_k / (w k)
    offset = np.hstack([np.zeros(harmonics - 1), (1 / (w * k)) @ E_b])
    return position, velocity, acceleration, offset, E_a, E_b


def optimise(spec: RobotSpec, settings: Settings = Settings()) -> Excitation:
    """The trajectory of least condition number within the bounds (module docstring).

    Raises
    ------
    UsageError
        An explicit-dynamics spec, fewer than 2 harmonics, a non-positive period.
    """
    if spec.explicit is not None:
        raise UsageError(f"{spec.source}: an explicit-dynamics spec has no parameter regressor to excite")
    if settings.harmonics < 2 or not settings.period > 0:
        raise UsageError("--harmonics must be at least 2 and --period positive")
    n, K = spec.nq, settings.harmonics
    chain = chain_from_spec(spec)
    base = base_parameters(chain, spec.parameter_values)
    regressor, _ = compile_function(numeric_base_regressor(chain, spec.parameter_values, base), GRID_POINTS)
    t = np.linspace(0.0, settings.period, GRID_POINTS, endpoint=False)
    position, velocity, acceleration, offset, E_a, E_b = _basis(K, settings.period, t)
    lower, upper, speed, accel = bounds(spec, settings)
    middle = (lower + upper) / 2
    free = 2 * (K - 1)

    def trajectory(x):
        X = x.reshape(n, free)
        q = (middle + X @ offset)[:, None] + X @ position.T  # (n, T)
        return q, X @ velocity.T, X @ acceleration.T

    def log_condition(x):
        q, dq, ddq = trajectory(x)
        W = regressor(q, dq, ddq)[0]  # (n, n_b T)
        W = W.reshape(n, GRID_POINTS, -1).transpose(1, 0, 2).reshape(GRID_POINTS * n, -1)
        singular = np.linalg.svd(W, compute_uv=False)
        return float(np.log(singular[0] / max(singular[-1], 1e-300)))

    # the limits as linear inequalities G x <= h, joint by joint
    blocks, limits = [], []
    for i in range(n):
        for rows, low, high, shift in ((position + offset, lower[i], upper[i], middle[i]),
                                       (velocity, -speed[i], speed[i], 0.0), (acceleration, -accel[i], accel[i], 0.0)):
            G = np.zeros((2 * GRID_POINTS, n * free))
            G[:GRID_POINTS, i * free:(i + 1) * free] = rows
            G[GRID_POINTS:, i * free:(i + 1) * free] = -rows
            blocks.append(G)
            limits.append(np.concatenate([np.full(GRID_POINTS, high - shift), np.full(GRID_POINTS, shift - low)]))
    G, h = np.vstack(blocks), np.concatenate(limits)
    rng = np.random.default_rng(settings.seed)
    x0 = rng.standard_normal(n * free) / np.tile(np.concatenate([np.arange(2, K + 1)] * 2), n)
    x0 *= 0.8 / max(np.max(G @ x0 / h), 1e-300)  # feasible: 80 % of the tightest limit
    start = np.exp(log_condition(x0))
    with progress.bar("excitation: SLSQP iterations", settings.iterations) as shown:
        found = scipy.optimize.minimize(
            log_condition, x0, method="SLSQP",
            constraints=[{"type": "ineq", "fun": lambda x: h - G @ x, "jac": lambda x: -G}],
            options={"maxiter": settings.iterations, "ftol": 1e-6}, callback=lambda _: shown.update(1))
    x = found.x if np.all(G @ found.x <= h * (1 + 1e-9)) else x0
    X = x.reshape(n, free)
    a, b = X[:, :K - 1] @ E_a.T, X[:, K - 1:] @ E_b.T
    q0 = middle + X @ offset
    return Excitation(a, b, q0, settings.period, float(np.exp(log_condition(x))), float(start))


def output_problem(settings: Settings, n: int, step: float, periods: int) -> str | None:
    """Why ``ctgen excite`` cannot run with these options for an arm of ``n`` joints, or
    None: the harmonics within MAX_HARMONICS, a seed >= 0, and the CSV within MAX_CSV_MB
    (``--dt 1e-7`` or ``--periods 100000`` asked for gigabytes and ended in a MemoryError)."""
    if settings.harmonics > MAX_HARMONICS:
        return f"--harmonics {settings.harmonics}: at most {MAX_HARMONICS}"
    if settings.seed < 0:
        return f"--seed {settings.seed}: must be >= 0"
    rows = periods * settings.period / step + 1
    megabytes = rows * (1 + 3 * n) * CSV_NUMBER_CHARS / 1e6
    if not megabytes <= MAX_CSV_MB:
        return (f"--dt {step:g} over --periods {periods} of {settings.period:g} s is {rows:.3g} rows, about "
                f"{megabytes:.3g} MB of CSV (at most {MAX_CSV_MB:g} MB): a larger --dt or fewer periods")
    return None


def csv_text(excitation: Excitation, step: float, periods: int = 1) -> str:
    """The trajectory as CSV: ``t, qr<i>, dqr<i>, ddqr<i>`` every ``step`` seconds over
    ``periods`` periods (the last instant, back at rest, included)."""
    count = round(periods * excitation.period / step)
    t = np.arange(count + 1) * step
    q, dq, ddq = excitation.sample(t)
    n = q.shape[1]
    header = ",".join(["t", *(f"qr{i + 1}" for i in range(n)), *(f"dqr{i + 1}" for i in range(n)),
                       *(f"ddqr{i + 1}" for i in range(n))])
    rows = np.hstack([t[:, None], q, dq, ddq])
    return header + "\n" + "\n".join(",".join(repr(float(v)) for v in row) for row in rows) + "\n"
