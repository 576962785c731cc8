"""Run, posture: the posture a task-space run holds when it is not told one.

A task-space reference starts at the tip's pose at the posture (``--q-rest``) and moves
from there: a line 0.1 m along x, a circle of 5 cm. A posture chosen without looking at the
arm is often near the edge of its reach. 0.5 rad at every joint leaves planar2 (reach 2 m)
1.94 m from its base and the UR5's elbow 0.5 rad from straight, so the default line drives
both arms into the straight-arm singularity. With the exact inverse the run then diverges.

So the default posture is the one of greatest manipulability of the tip's position
(Yoshikawa 1985): w(q) = sqrt(det(J_v J_v^T)), the product of the singular values of the
position rows J_v of the tip's geometric Jacobian over the directions the task controls.
w is zero exactly at the singularities of position and largest, for the arms here, well
inside the reach (planar2: the elbow at a right angle, q2 = pi/2 for any q1). The search
starts from a fixed posture and runs scipy's L-BFGS-B within the joint ranges, so the
posture is the same on every run. Only the position rows count, so the measure has one unit
(m, for revolute joints). For the UR5 this posture also takes the wrist's smallest singular
value from 0.08 to 0.17.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

#: The search stays this fraction of each joint's range inside it, at the middle: the
#: posture is held by a feedback law, and a limit is no place to hold an arm.
RANGE_FRACTION = 0.9
#: L-BFGS-B's iterations: the arms here converge in 10-20.
MAX_ITERATIONS = 200
#: The search adds this to every singular value (m): far below any arm's at its optimum
#: (0.2-1 m here), and it gives log w a finite slope to follow from a start at a
#: singularity, where a singular value is 0 or rounding.
SINGULAR_FLOOR = 1e-9


def position_rank(nq: int, task_rows: int) -> int:
    """How many directions of the tip's position the task controls.

    Parameters
    ----------
    nq : int
        Joints.
    task_rows : int
        Rows of J the task laws use (the size of the generated ``Lambda``): 6 for an arm
        of 6 or more joints, else the position rows of J that are not identically zero.
    """
    return min(3, task_rows, nq)


def log_manipulability(J: np.ndarray, rank: int, floor: float = 0.0) -> float:
    """log w of Yoshikawa's manipulability of the tip's position.

    Parameters
    ----------
    J : ndarray, shape (6, n)
        The tip's geometric Jacobian, rows 1-3 the velocity of its origin (m/rad).
    rank : int
        Directions of position the task controls (:func:`position_rank`).
    floor : float
        Added to each singular value (m): 0 for w itself, SINGULAR_FLOOR in the search.

    Returns
    -------
    float
        The sum of the logs of the ``rank`` largest singular values of ``J[:3]``, each
        plus ``floor``; -inf at a singularity of the position when ``floor`` is 0.
    """
    singular = np.linalg.svd(np.asarray(J, dtype=float)[:3], compute_uv=False)[:rank]
    with np.errstate(divide="ignore"):
        return float(np.sum(np.log(singular + floor)))


def search_bounds(lower: list, upper: list, revolute: list, start: list) -> list[tuple]:
    """L-BFGS-B's bounds, per joint.

    Parameters
    ----------
    lower, upper : list of float or None
        The joints' position limits (rad or m), None where unknown.
    revolute : list of bool
    start : list of float
        Where the search starts.

    Returns
    -------
    list of (low, high)
        RANGE_FRACTION of a joint's range about its middle; without a range, a revolute
        joint's full turn about its start (every angle once), and a prismatic joint held
        at its start (the tip's w often grows without bound with its travel).
    """
    bounds = []
    for low, high, turns, at in zip(lower, upper, revolute, start):
        if low is not None and high is not None:
            middle, half = 0.5 * (low + high), 0.5 * RANGE_FRACTION * (high - low)
            bounds.append((middle - half, middle + half))
        elif turns:
            bounds.append((at - math.pi, at + math.pi))
        else:
            bounds.append((at, at))
    return bounds


def most_manipulable_posture(jacobian: Callable[[np.ndarray], np.ndarray], start: list, bounds: list[tuple],
                             rank: int) -> np.ndarray:
    """The posture of locally greatest position manipulability, searched from ``start``.

    Parameters
    ----------
    jacobian : callable
        q (n,) -> the tip's J (6, n).
    start : list of float, length n
        Where the search starts (rad or m), inside ``bounds``.
    bounds : list of (low, high)
        Per joint (:func:`search_bounds`).
    rank : int
        Directions of position the task controls.

    Returns
    -------
    ndarray, shape (n,)
        A local maximum of :func:`log_manipulability` within ``bounds`` (L-BFGS-B with a
        finite-difference gradient); ``start`` itself when the search finds nothing better.
    """
    from scipy.optimize import minimize  # scipy.optimize's import is a third of a second

    def cost(q):
        J = np.asarray(jacobian(q), dtype=float)
        return -log_manipulability(J, rank, SINGULAR_FLOOR) if np.isfinite(J).all() else math.inf

    x0 = np.asarray(start, dtype=float)
    found = minimize(cost, x0, method="L-BFGS-B", bounds=bounds, options={"maxiter": MAX_ITERATIONS})
    return found.x if found.fun < cost(x0) else x0
