"""Simulate, example: Lewis et al. Example 3.4-1, the defaults of simulation and analysis.

The numbers are written once, in the C runtime's ``ctgen_defaults.h``; this module reads
its ``#define CTGEN_DEFAULT_<NAME> <value>`` lines, so ``ctgen_sim``, ``ctgen simulate``,
``ctgen demo`` and ``ctgen robustness`` cannot disagree.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

from ctgen.build.host import runtime_dir


def _defaults(prefix: str) -> dict:
    """``runtime_c/ctgen_defaults.h``'s ``#define CTGEN_<prefix>DEFAULT_<NAME> <value>`` lines as
    {name in lower case: value}."""
    text = (runtime_dir() / "ctgen_defaults.h").read_text()
    pattern = re.compile(rf"^#define CTGEN_{prefix}DEFAULT_([A-Z0-9_]+) (\S+)$", re.MULTILINE)
    return {name.lower(): float(value) for name, value in pattern.findall(text)}


@dataclass(frozen=True)
class Example341:
    """The book's example: gains, reference, integration (SI units, rad).

    Attributes
    ----------
    t_end, step : float
        Simulated time and RK4 step (s).
    kp, kv, ki : float
        Gains of every joint (1/s^2, 1/s, 1/s^3 for the computed-torque laws).
    amp, period, offset : float
        The sine reference qr_i = offset + amp sin(2 pi t / period + (i - 1) pi / 2).
    q_start, q_end, move_time : float
        The default rest-to-rest quintic.
    """

    t_end: float
    step: float
    kp: float
    kv: float
    ki: float
    amp: float
    period: float
    offset: float
    q_start: float
    q_end: float
    move_time: float


@functools.cache
def adaptive_defaults() -> dict:
    """The adaptive laws' defaults (ctgen's, not the book's), from ``runtime_c/ctgen_defaults.h``'s
    CTGEN_ADAPTIVE_DEFAULT_ lines: ``lambda`` (1/s), ``kd_per_inertia`` (Kd is that times the
    controller model's M_ii at q0, 1/s) and ``gamma``."""
    return _defaults("ADAPTIVE_")


@functools.cache
def robust_defaults() -> dict:
    """The robust laws' defaults (ctgen's), from ``runtime_c/ctgen_defaults.h``'s
    CTGEN_ROBUST_DEFAULT_ lines: ``eps``, the boundary layer (rad/s)."""
    return _defaults("ROBUST_")


@functools.cache
def example_3_4_1() -> Example341:
    """The values of ``runtime_c/ctgen_defaults.h``."""
    return Example341(**_defaults(""))
