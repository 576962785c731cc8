"""Simulate, posture: the posture a task-space run holds when it is not told one.

A task-space reference starts at the tip's pose at the posture (``--q-rest``) and moves
from there: a line 0.1 m along x, a circle of 5 cm. A posture chosen without looking at the
arm is often near the edge of its reach. 0.5 rad at every joint leaves planar2's tip
1.94 m from its base (reach 2 m) and the UR5's elbow 0.5 rad from straight, so the default
line drives both arms into the straight-arm singularity. With the exact inverse the run
then diverges.

So the default posture maximises, near a fixed start, a product of Yoshikawa's (1985)
manipulability measures. Each is the product of the singular values of a part of the tip's
geometric Jacobian J (sqrt(det(A A^T)) for a part A of full row rank):

- w_p of the position rows, over the directions of position the task controls. It is zero
  at the singularities of position, such as the straight arm, and largest well inside the
  reach: planar2's elbow at a right angle (q2 = pi/2, whatever q1).
- w_t of all six rows, when the task has them (an arm of six or more joints; ``Lambda``'s
  size tells). It is zero at every singularity the laws meet, the wrist's too. Scaling the
  rotation rows (their unit) scales w_t and not its maximiser.

The measure is w_p^2 w_t. The weights were chosen by running the three default
references with both laws on planar2, the puma560, the Stanford arm, the UR5 and the Panda
(30 runs, all of which track): with w_p alone the Stanford arm lines its tool up with its
forearm (wrist 2 at 0, a wrist singularity) and diverges; with w_p w_t the Panda's pose
run diverges, its elbow straightening on the way. The search is scipy's L-BFGS-B from the
start, within a quarter turn of it at every revolute joint and within the joint ranges, so
the posture is the same on every run and near the start: further away the measure's
maxima are postures no one holds an arm in (the puma560, which has no limits, searched
within half a turn either way, folded its upper arm back under itself, q2 = -2.58 and
q3 = -2.64). It is a local maximum, and it
promises nothing about the floor, collisions or a reference the user chose.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ctgen.spec.types import JointSpec

#: Where the search starts: this angle (rad) at every joint, away from the straight-arm and
#: aligned-wrist singularities that q = 0 is for many arms (ctgen_sim's own default
#: posture, runtime_c/sim_main.c).
START_ANGLE = 0.5
#: The search stays this fraction of each joint's range inside it, at the middle: the
#: posture is held by a feedback law, and a limit is no place to hold an arm.
RANGE_FRACTION = 0.9
#: ... and within this of the start at every revolute joint, a quarter turn (module docstring).
SEARCH_TURN = math.pi / 2
#: A joint with one limit known keeps this far from it (rad): the 5 % RANGE_FRACTION leaves
#: at each end of a range as wide as the search's window, 2 SEARCH_TURN.
LONE_LIMIT_MARGIN = 0.5 * (1 - RANGE_FRACTION) * 2 * SEARCH_TURN
#: A posture is used rounded to this many decimals (rad or m): the measure is flat at its
#: maximum, so rounding costs nothing there, and the printed posture is the one run, on a
#: machine whose last bits of J differ too.
DECIMALS = 4
#: L-BFGS-B's iterations: the arms here converge in 10-30.
MAX_ITERATIONS = 200
#: The search adds this to every singular value (m or 1). At a singular start a singular
#: value is 0 or rounding, and its log would give the finite-difference gradient a noise
#: that pushed a joint w does not depend on to the edge of its quarter turn (planar2
#: straight at the start: q1 0.5 -> 2.07 or -1.07 with 1e-9). 1e-4 bounds that noise and
#: is three orders below the arms' singular values at their optimum (0.1-2 here).
SINGULAR_FLOOR = 1e-4


def log_manipulability(A: np.ndarray, count: int, floor: float = 0.0) -> float:
    """log of Yoshikawa's manipulability of the rows ``A`` of a Jacobian.

    Parameters
    ----------
    A : ndarray, shape (m, n)
        Rows of the tip's geometric Jacobian (m/rad for position, 1 for rotation).
    count : int
        How many singular values count: the directions the task controls in these rows.
    floor : float
        Added to each singular value: 0 for w itself, SINGULAR_FLOOR in the search.

    Returns
    -------
    float
        The sum of the logs of the ``count`` largest singular values of ``A``, each plus
        ``floor``; -inf where one of them is 0 and ``floor`` is 0.
    """
    singular = np.linalg.svd(np.asarray(A, dtype=float), compute_uv=False)[:count]
    with np.errstate(divide="ignore"):
        return float(np.sum(np.log(singular + floor)))


def log_posture_measure(J: np.ndarray, task_rows: int, floor: float = 0.0) -> float:
    """log (w_p^2 w_t), the measure the default posture maximises (module docstring).

    Parameters
    ----------
    J : ndarray, shape (6, n)
        The tip's geometric Jacobian, rows 1-3 the velocity of its origin.
    task_rows : int
        Rows of J the task laws use (the size of the generated ``Lambda``): 6, or the
        position rows that are not identically zero (then the task is position only).
    floor : float
        As for :func:`log_manipulability`.
    """
    n = J.shape[1]
    position = 2.0 * log_manipulability(J[:3], min(3, task_rows, n), floor)
    return position + log_manipulability(J, 6, floor) if task_rows == 6 else position


def search_start(joints: list[JointSpec]) -> list[float]:
    """START_ANGLE at every joint, or inside a joint's range where it is not: the range's
    midpoint, or START_ANGLE in from the one limit known."""
    out = []
    for joint in joints:
        low, high = joint.lower, joint.upper
        if (low is None or low < START_ANGLE) and (high is None or START_ANGLE < high):
            out.append(START_ANGLE)
        elif low is not None and high is not None:
            out.append(0.5 * (low + high))
        else:
            out.append(high - START_ANGLE if high is not None else low + START_ANGLE)
    return out


def search_bounds(joints: list[JointSpec], start: list[float]) -> list[tuple]:
    """L-BFGS-B's bounds, per joint.

    Parameters
    ----------
    joints : list of JointSpec
        Their position limits (rad or m), where known.
    start : list of float
        Where the search starts (:func:`search_start`).

    Returns
    -------
    list of (low, high)
        RANGE_FRACTION of a joint's range about its middle; a lone limit moved in by
        LONE_LIMIT_MARGIN; for a revolute joint, within SEARCH_TURN of its start (moved
        into the range first); a prismatic joint without both limits held at its start
        (the tip's w grows without bound with its travel).
    """
    bounds = []
    for joint, at in zip(joints, start):
        low, high = joint.lower, joint.upper
        if joint.type != "revolute" and (low is None or high is None):
            bounds.append((at, at))
            continue
        if low is not None and high is not None:
            middle, half = 0.5 * (low + high), 0.5 * RANGE_FRACTION * (high - low)
            low, high = middle - half, middle + half
        else:
            low = -math.inf if low is None else low + LONE_LIMIT_MARGIN
            high = math.inf if high is None else high - LONE_LIMIT_MARGIN
        if joint.type == "revolute":
            at = min(max(at, low), high)
            low, high = max(low, at - SEARCH_TURN), min(high, at + SEARCH_TURN)
        bounds.append((low, high))
    return bounds


def most_manipulable_posture(jacobian: Callable[[np.ndarray], np.ndarray], start: list, bounds: list[tuple],
                             task_rows: int) -> np.ndarray:
    """A local maximum of :func:`log_posture_measure` searched from ``start``.

    Parameters
    ----------
    jacobian : callable
        q (n,) -> the tip's J (6, n).
    start : list of float, length n
        Where the search starts (rad or m); moved into ``bounds`` first.
    bounds : list of (low, high)
        Per joint (:func:`search_bounds`).
    task_rows : int
        Rows of J the task laws use.

    Returns
    -------
    ndarray, shape (n,)
        The maximum L-BFGS-B finds (a finite-difference gradient) within ``bounds``, or
        the start (in bounds) when it finds nothing better.
    """
    from scipy.optimize import minimize  # scipy.optimize's import is a third of a second

    def cost(q):
        J = np.asarray(jacobian(q), dtype=float)
        return -log_posture_measure(J, task_rows, SINGULAR_FLOOR) if np.isfinite(J).all() else math.inf

    x0 = np.clip(np.asarray(start, dtype=float), [low for low, _ in bounds], [high for _, high in bounds])
    found = minimize(cost, x0, method="L-BFGS-B", bounds=bounds, options={"maxiter": MAX_ITERATIONS})
    return found.x if found.fun < cost(x0) else x0
