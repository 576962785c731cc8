"""Simulate, reference fit: the sine a joint-space run follows on an arm with limits when it
is not told where.

The default reference is Example 3.4-1's, qr_i = 0.1 sin(pi t + (i - 1) pi / 2) about q = 0,
made for planar2. On a real arm q = 0 is often outside a joint's range (the Panda's fourth
joint lives in [-3.07, -0.07] rad) or a posture whose gravity torque exceeds an effort limit
(Baxter's shoulder at q = 0 holds its arm out level: 55 N m against 50). So, on an arm whose
spec gives joint ranges or effort limits, and only when the run is told neither
``reference.offset`` nor ``reference.amplitude``:

1. the offset is the middle of each joint's range (0 where a joint has none);
2. the amplitude is the book's 0.1 rad, or less where a range is narrower, so that the
   sine stays RANGE_FRACTION inside it;
3. where the URDF gives effort limits and the torque of the reference at that posture,
   M(qr) ddqr + N(qr, dqr) by the run's own compiled ``id`` with the controller's numbers
   (what ct_pd commands on the reference, the start of every default run), exceeds
   EFFORT_FRACTION of a limit, the offset moves to the posture, within the ranges and
   SEARCH_TURN of the middle, that minimises the largest ratio |tau_i| / effort_i along the
   reference, plus DISTANCE_WEIGHT times the mean squared distance from the middle (scipy's
   Powell; a local minimum near the middle, which promises nothing about collisions or the
   floor), if there the torque is within the limits; else the middle stays, and the run's
   effort warning says what is left.

planar2 and the other built-ins without limits keep the book's reference to the digit. The
run's summary prints the posture chosen.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ctgen.spec.types import JointSpec

#: The sine keeps this fraction of each half-range: its peaks stay 5 % inside the limits.
RANGE_FRACTION = 0.95
#: The reference's torque may reach this fraction of an effort limit before the offset moves:
#: the feedback adds to it when the plant is not the model.
EFFORT_FRACTION = 0.8
#: The effort search moves each revolute joint at most this far from its range's middle (rad).
SEARCH_TURN = math.pi / 2
#: Offsets are used rounded to this many decimals (rad or m), so the printed posture is the
#: one run.
DECIMALS = 4
#: The reference samples the effort search evaluates the torque at (evenly spaced rows).
SEARCH_SAMPLES = 100
#: The effort search's cost adds this times the mean squared distance from the middle
#: (per rad^2): a joint whose offset does not change the torque (a vertical first axis)
#: stays at its middle instead of wandering to a bound.
DISTANCE_WEIGHT = 1e-3


@dataclass(frozen=True)
class FittedSine:
    """The sine chosen for an arm: ``offset`` and ``amplitude`` (rad or m, per joint); the
    offset is the ranges' middle unless the effort search moved it."""

    offset: list
    amplitude: list


def has_limits(joints: list[JointSpec]) -> bool:
    """Whether any joint has a position range or an effort limit (a URDF arm usually has)."""
    return any((j.lower is not None and j.upper is not None) or j.effort is not None for j in joints)


def range_middle(joints: list[JointSpec]) -> np.ndarray:
    """The middle of each joint's range, 0 where a joint has no range (rad or m), shape (n,)."""
    return np.array([0.5 * (j.lower + j.upper) if j.lower is not None and j.upper is not None else 0.0
                     for j in joints])


def fitting_amplitude(joints: list[JointSpec], amplitude: float) -> np.ndarray:
    """``amplitude``, or RANGE_FRACTION of the half-range where that is smaller, shape (n,)."""
    return np.array([min(amplitude, RANGE_FRACTION * 0.5 * (j.upper - j.lower))
                     if j.lower is not None and j.upper is not None else amplitude for j in joints])


def offset_bounds(joints: list[JointSpec], middle: np.ndarray, amplitude: np.ndarray) -> list[tuple]:
    """Where the effort search may put each joint's offset: the sine inside the range, and a
    revolute joint within SEARCH_TURN of the middle (a prismatic one without a range stays)."""
    bounds = []
    for joint, centre, a in zip(joints, middle, amplitude):
        low, high = (centre - SEARCH_TURN, centre + SEARCH_TURN) if joint.type == "revolute" else (centre, centre)
        if joint.lower is not None and joint.upper is not None:
            low, high = max(low, joint.lower + a), min(high, joint.upper - a)
        bounds.append((float(low), float(max(low, high))))
    return bounds


def worst_effort_ratio(torque: Callable[[np.ndarray], np.ndarray], offset: np.ndarray, efforts: np.ndarray) -> float:
    """max over the samples and the joints with a limit of |tau_i| / effort_i, ``torque``
    mapping an offset (n,) to the reference's torques (samples, n) about it."""
    limited = np.isfinite(efforts)
    return float(np.max(np.abs(torque(offset)[:, limited]) / efforts[limited])) if limited.any() else 0.0


def fit(joints: list[JointSpec], amplitude: float, torque: Callable[[np.ndarray], np.ndarray] | None) -> FittedSine:
    """The sine of a run on an arm with limits (module docstring).

    Parameters
    ----------
    joints : list of JointSpec
        Their ranges (rad or m) and effort limits (N m or N), where known.
    amplitude : float
        The default amplitude (rad or m), Example 3.4-1's.
    torque : callable or None
        offset (n,) -> the reference's torques (samples, n) about that offset; None when no
        joint has an effort limit.

    Returns
    -------
    FittedSine
    """
    middle = range_middle(joints)
    amplitudes = fitting_amplitude(joints, amplitude)
    efforts = np.array([j.effort if j.effort is not None else np.inf for j in joints])
    offset = middle
    if torque is not None and worst_effort_ratio(torque, middle, efforts) > EFFORT_FRACTION:
        from scipy.optimize import minimize  # scipy.optimize's import is a third of a second

        bounds = offset_bounds(joints, middle, amplitudes)

        def cost(x: np.ndarray) -> float:
            return worst_effort_ratio(torque, x, efforts) + DISTANCE_WEIGHT * float(np.mean((x - middle) ** 2))

        found = minimize(cost, middle, method="Powell", bounds=bounds)
        if worst_effort_ratio(torque, np.round(found.x, DECIMALS), efforts) <= 1:  # else the warning says it
            offset = found.x
    return FittedSine([round(float(v), DECIMALS) + 0.0 for v in offset],
                      [round(float(v), DECIMALS) + 0.0 for v in amplitudes])
