"""A minimum-effort point-to-point motion of the UR5, optimised in CasADi on ctgen's dynamics
and played open loop in ctgen's C runtime.

    python docs/examples/ur5_min_effort.py [--intervals N] [--duration T]

The UR5 is example-robot-data's URDF (``pip install example-robot-data``, a test extra),
with its joint limits: effort 150 N m (shoulders, elbow) and 28 N m (wrists), velocity 3.15
and 3.2 rad/s, and the position limits. The problem, by multiple shooting on
``robot.casadi()["step"]`` (one RK4 step of the generated forward dynamics, tau held over
each of N intervals of h = T / N), solved with CasADi's Opti and the IPOPT its wheel ships:

    minimise  sum_k |tau_k|^2 h
    subject to  (q, dq)_k+1 = step(q_k, dq_k, tau_k, h),  k = 0 .. N-1
                q_0 = q0, dq_0 = 0, q_N = q1, dq_N = 0      (rest to rest)
                |tau_k| <= effort, |dq_k| <= velocity, lower <= q_k <= upper

from the home posture q0 = (0, -pi/2, pi/2, -pi/2, -pi/2, 0) to q1 = q0 + (1, -1, 1, 0, 0, 0)
rad in T = 1 s. The optimal torques are then replayed open loop, without feedback, in the C
runtime: its RK4 (``ctgen_rk4_step_mech``, runtime_c/rk4.c) of the generated ``ur5_fd``,
one step per interval with the torque held (runtime_c/replay.c, compiled for the UR5 with
the build cache's helpers and called through ctypes). Prints the solver's status, the cost,
the solve time, the peak torques and velocities against their limits, and how far the
replay ends from the goal: within 1e-3 rad (tests/test_ur5_min_effort.py checks it).
docs/optimisation.md explains it. The first run generates and compiles the UR5's fd (cached).
"""

from __future__ import annotations

import argparse
import ctypes
import importlib.metadata
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

import ctgen
from ctgen.build import host
from ctgen.build.cache import cached_generation

#: The goal the replay must reach (rad).
GOAL_TOLERANCE = 1e-3
HOME = np.array([0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0])
MOVE = np.array([1.0, -1.0, 1.0, 0.0, 0.0, 0.0])
#: runtime_c/replay.c's CTGEN_OK.
CTGEN_OK = 0


def ur5_urdf() -> Path:
    robots = importlib.metadata.distribution("example-robot-data").locate_file(
        "cmeel.prefix/share/example-robot-data/robots")
    return Path(str(robots)) / "ur_description" / "urdf" / "ur5_robot.urdf"


@dataclass(frozen=True)
class Limits:
    """A spec's joint limits as arrays (from its URDF's <limit>)."""

    effort: np.ndarray     # N m
    velocity: np.ndarray   # rad/s
    lower: np.ndarray      # rad
    upper: np.ndarray      # rad

    @classmethod
    def of(cls, robot: ctgen.Robot) -> Limits:
        joints = robot.spec.joints
        values = {name: np.array([getattr(j, name) for j in joints], dtype=float)
                  for name in ("effort", "velocity", "lower", "upper")}
        missing = [j.name for j in joints if None in (j.effort, j.velocity, j.lower, j.upper)]
        if missing:
            raise SystemExit(f"ur5_min_effort: joints without effort, velocity or position limits: {missing}")
        return cls(**values)


@dataclass(frozen=True)
class Solution:
    """The optimal motion: status and cost (N^2 m^2 s), the solve's wall time (s), and
    the N torques (N x n, N m), N + 1 positions and velocities ((N + 1) x n) at h (s)."""

    status: str
    success: bool
    iterations: int
    cost: float
    seconds: float
    h: float
    tau: np.ndarray
    q: np.ndarray
    dq: np.ndarray


def solve(functions: dict, limits: Limits, q0: np.ndarray, q1: np.ndarray, duration: float,
          intervals: int) -> Solution:
    """Minimum effort from rest at q0 to rest at q1 by multiple shooting on ``step``."""
    step, gravity = functions["step"], functions["G"]
    n, h = len(q0), duration / intervals
    opti = ca.Opti()
    q, dq, tau = opti.variable(n, intervals + 1), opti.variable(n, intervals + 1), opti.variable(n, intervals)
    cost = 0
    for k in range(intervals):
        q_next, dq_next = step(q[:, k], dq[:, k], tau[:, k], h)
        opti.subject_to(q[:, k + 1] == q_next)
        opti.subject_to(dq[:, k + 1] == dq_next)
        cost += ca.sumsqr(tau[:, k]) * h
    opti.minimize(cost)
    opti.subject_to(q[:, 0] == q0)
    opti.subject_to(dq[:, 0] == 0)
    opti.subject_to(q[:, intervals] == q1)
    opti.subject_to(dq[:, intervals] == 0)
    opti.subject_to(opti.bounded(-limits.effort, tau, limits.effort))
    opti.subject_to(opti.bounded(-limits.velocity, dq, limits.velocity))
    opti.subject_to(opti.bounded(limits.lower, q, limits.upper))
    # a straight line at rest, holding the start's gravity torque
    opti.set_initial(q, q0[:, None] + np.outer(q1 - q0, np.linspace(0, 1, intervals + 1)))
    opti.set_initial(tau, np.tile(np.array(gravity(q0)).reshape(n, 1), (1, intervals)))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
    start = time.perf_counter()
    try:
        found = opti.solve()
    except RuntimeError:  # not converged: report it with the last iterate
        found = opti.debug
    seconds = time.perf_counter() - start
    stats = found.stats()
    return Solution(stats["return_status"], bool(stats["success"]), int(stats["iter_count"]), float(found.value(cost)),
                    seconds, h, np.array(found.value(tau)).T.reshape(intervals, n),
                    np.array(found.value(q)).T, np.array(found.value(dq)).T)


def replay_library(robot: ctgen.Robot) -> ctypes.CDLL:
    """runtime_c/replay.c with rk4.c and the generated ``<r>_fd`` as a shared library
    (cached): the C runtime's RK4 of the generated forward dynamics."""
    folder, _ = cached_generation(robot.spec)
    runtime, name = host.runtime_dir(), robot.name
    objects = host.compile_objects(folder, name, ["fd"])
    flags = (f"-I{runtime}", f"-I{folder}", f"-DCTGEN_ROBOT={name}", f"-DCTGEN_ROBOT_UC={name.upper()}",
             f'-DCTGEN_ROBOT_HEADER="{name}.h"', str(runtime / "rk4.c"), *map(str, objects))
    includes = (runtime / "rk4.c", runtime / "ctgen_math.h", runtime / "ctgen_runtime.h",
                runtime / "robot_binding.h", folder / f"{name}.h")
    library = ctypes.CDLL(str(host.compile_shared(runtime / "replay.c", f"ctgen_replay_{name}", includes, flags)))
    real = ctypes.POINTER(ctypes.c_double)
    library.ctgen_replay.argtypes = [ctypes.c_long, ctypes.c_double, real, real, real, real]
    library.ctgen_replay.restype = ctypes.c_int
    library.ctgen_replay_nq.restype = ctypes.c_int
    return library


def replay(library: ctypes.CDLL, q0: np.ndarray, tau: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """The state after playing ``tau`` (steps x n) open loop from rest at q0."""
    if library.ctgen_replay_nq() != len(q0):
        raise ValueError("the replay library is another robot's")
    real = ctypes.POINTER(ctypes.c_double)
    q, dq = np.array(q0, dtype=float), np.zeros(len(q0))
    torques = np.ascontiguousarray(tau, dtype=float)
    status = library.ctgen_replay(len(torques), h, torques.ctypes.data_as(real), None, q.ctypes.data_as(real),
                                  dq.ctypes.data_as(real))
    if status != CTGEN_OK:
        raise RuntimeError(f"ctgen_replay failed with status {status}")
    return q, dq


@dataclass(frozen=True)
class Result:
    solution: Solution
    limits: Limits
    q1: np.ndarray
    q_end: np.ndarray      # replayed in C (rad)
    dq_end: np.ndarray     # rad/s
    hold_cost: float       # sum |G(q0)|^2 h over the same time: holding the start (N^2 m^2 s)

    @property
    def goal_error(self) -> float:
        """max |q - q1| at the end of the replay (rad)."""
        return float(np.abs(self.q_end - self.q1).max())


def run(intervals: int = 50, duration: float = 1.0) -> Result:
    robot = ctgen.load(str(ur5_urdf()))
    limits = Limits.of(robot)
    q0, q1 = HOME, HOME + MOVE
    functions = robot.casadi()
    solution = solve(functions, limits, q0, q1, duration, intervals)
    q_end, dq_end = replay(replay_library(robot), q0, solution.tau, solution.h)
    hold_cost = float(ca.sumsqr(functions["G"](q0))) * duration
    return Result(solution, limits, q1, q_end, dq_end, hold_cost)


def show(values) -> str:
    return np.array2string(np.asarray(values), precision=2, suppress_small=True, separator=", ")


def report(result: Result, intervals: int, duration: float) -> list[str]:
    """The lines the example prints."""
    s, limits = result.solution, result.limits
    reached = "within" if result.goal_error < GOAL_TOLERANCE else "NOT within"
    return [
        f"UR5, rest to rest in {duration:g} s: q0 = {show(HOME)}, q1 = q0 + {show(MOVE)} rad",
        f"multiple shooting on ur5_step: {intervals} intervals of {s.h * 1e3:g} ms, tau held over each",
        f"IPOPT: {s.status} after {s.iterations} iterations, {s.seconds:.2f} s",
        f"minimum effort: sum |tau|^2 h = {s.cost:.3f} N^2 m^2 s (holding q0 as long: {result.hold_cost:.3f})",
        f"peak |tau| = {show(np.abs(s.tau).max(axis=0))} N m, limits {show(limits.effort)}",
        f"peak |dq| = {show(np.abs(s.dq).max(axis=0))} rad/s, limits {show(limits.velocity)}",
        "replayed open loop in the C runtime (ctgen_rk4_step_mech of ur5_fd, one step per interval):",
        f"  max |q - q1| = {result.goal_error:.1e} rad, max |dq| = {np.abs(result.dq_end).max():.1e} rad/s at the "
        f"end: {reached} {GOAL_TOLERANCE:g} rad of the goal",
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--intervals", type=int, default=50, help="shooting intervals N (default 50)")
    parser.add_argument("--duration", type=float, default=1.0, help="time of the motion T (s, default 1)")
    args = parser.parse_args(argv)
    result = run(args.intervals, args.duration)
    print("\n".join(report(result, args.intervals, args.duration)))
    return 0 if result.solution.success and result.goal_error < GOAL_TOLERANCE else 1


if __name__ == "__main__":
    raise SystemExit(main())
