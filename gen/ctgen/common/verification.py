"""Common, verification: the toolkit every check is built from, with named tolerances.

``ctgen validate``, ``ctgen derivatives`` and ``ctgen build --run`` compare numbers from
the generated C with independent references through these functions: errors relative to
the reference's size (:func:`relative_error`), residuals of linear solves, Jacobians by
central differences, and :class:`Check` / :class:`Report`, the rows and table they print.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

#: Two exact formulations in double precision differ by rounding only: a few hundred
#: flops at eps = 2.2e-16 each, so 1e-12 relative leaves two orders of margin.
EXACT_TOLERANCE = 1e-12
#: Central differences with step FD_STEP: truncation ~ FD_STEP^2 |N'''| ~ 1e-10 and
#: rounding ~ eps |N| / FD_STEP ~ 1e-11 |N|, so 1e-7 is a safe bound relative to the
#: larger of the Jacobian and the function it differentiates (q, dq are O(1) rad, rad/s).
FD_STEP = 1e-5
FD_TOLERANCE = 1e-7
#: Errors are relative to the reference's size, but never to less than this (in the
#: quantity's SI unit), so that values near zero are compared absolutely.
SCALE_FLOOR = 1e-3

def relative_error(value, reference, scale: float = 0.0) -> float:
    """max |value - reference| / max(max |reference|, scale, SCALE_FLOOR).

    ``scale`` is the size of the terms that were summed into ``value`` where that can
    exceed the result (cancellation), so rounding is judged against what was rounded.
    """
    value, reference = np.asarray(value, float), np.asarray(reference, float)
    return float(np.max(np.abs(value - reference)) / max(np.max(np.abs(reference)), scale, SCALE_FLOOR))


@dataclass
class Check:
    quantity: str
    reference: str
    tolerance: float
    worst: float = 0.0

    def record(self, error: float) -> None:
        self.worst = max(self.worst, error) if np.isfinite(error) else np.inf

    @property
    def passed(self) -> bool:
        return self.worst <= self.tolerance


@dataclass
class Report:
    robot: str
    samples: int
    checks: list = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """Every check passed; a report that checked nothing has not passed."""
        return bool(self.checks) and all(c.passed for c in self.checks)

    def to_dict(self) -> dict:
        """Every check as JSON-ready data (``ctgen derivatives --json``)."""
        return {"robot": self.robot, "samples": self.samples, "passed": self.passed,
                "checks": [{**asdict(c), "worst": c.worst if np.isfinite(c.worst) else None,
                            "passed": c.passed} for c in self.checks]}

    def table(self) -> str:
        """One row per check: function, reference, worst relative error, tolerance, result."""
        width = max([9, *(len(c.reference) for c in self.checks)])
        names = max([8, *(len(c.quantity) for c in self.checks)])
        rows = [f"{self.robot}: {self.samples} seeded random states per check",
                f"{'function':<{names}} {'reference':<{width}} {'worst rel. error':>16} {'tolerance':>10}  result"]
        for c in self.checks:
            rows.append(f"{c.quantity:<{names}} {c.reference:<{width}} {c.worst:>16.3e} {c.tolerance:>10.0e}  "
                        f"{'ok' if c.passed else 'FAIL'}")
        rows.append("all checks passed" if self.passed else "SOME CHECKS FAILED")
        return "\n".join(rows)


def random_states(n: int, samples: int, seed: int):
    """Seeded (q, dq, qdd, tau) draws: q in [-pi, pi], dq in [-2, 2], qdd in [-5, 5], tau in [-20, 20]."""
    rng = np.random.default_rng(seed)
    for _ in range(samples):
        yield (rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n),
               rng.uniform(-5, 5, n), rng.uniform(-20, 20, n))


def solve_error(M, x, b) -> float:
    """Backward error of x as a solution of M x = b: |M x - b| / (|M| |x| + |b|).

    Forward errors of a linear solve grow with cond(M) (1e4 for wrists with small
    inertias); the residual does not, so it is held to the rounding tolerance.
    """
    M, x, b = (np.asarray(v, float) for v in (M, x, b))
    scale = np.abs(M).max() * np.abs(x).max() + np.abs(b).max()
    return float(np.abs(M @ x - b).max() / max(scale, SCALE_FLOOR))


def derivative_error(jacobian, reference, function_value) -> float:
    """Like :func:`relative_error`, but relative to the differentiated function's size too.

    Finite-difference rounding scales with |f|, not with |df/dx|, so a Jacobian with small
    entries is judged against the size of f.
    """
    scale = max(np.max(np.abs(reference)), np.max(np.abs(function_value)), SCALE_FLOOR)
    return float(np.max(np.abs(np.asarray(jacobian) - reference)) / scale)


def central_difference(f, x: np.ndarray, step: float = FD_STEP) -> np.ndarray:
    """Jacobian of a vector function f(x) by central differences, shape (m, len(x)).

    Parameters
    ----------
    f : callable
        Array of shape (n,) -> array-like of m values (any shape; flattened).
    x : numpy.ndarray, shape (n,)
    step : float
        FD_STEP by default (see there for the error it makes).
    """
    x = np.asarray(x, float)
    columns = []
    for j in range(len(x)):
        e = np.zeros(len(x))
        e[j] = step
        columns.append((np.asarray(f(x + e), float).ravel() - np.asarray(f(x - e), float).ravel()) / (2 * step))
    return np.column_stack(columns)
