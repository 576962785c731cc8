"""Simulate, plot: a closed-loop run's tracking errors and torques, like the textbook's figures."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")  # files only; never needs a display
import matplotlib.pyplot as plt  # noqa: E402


def errors_and_torques(result, robot: str, path: Path) -> None:
    """Two stacked panels against time: e_i = qr_i - q_i (rad) and tau_i (N m), as a PNG
    at ``path`` (written directly: the caller stages it, see ctgen.common.files)."""
    errors, torques = result.block("e"), result.block("tau")
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i in range(errors.shape[1]):
        top.plot(result.t, errors[:, i], label=f"e{i + 1}")
        bottom.plot(result.t, torques[:, i], label=f"tau{i + 1}")
    top.set_ylabel("tracking error (rad)")
    top.set_title(f"{robot}: computed-torque tracking")
    bottom.set_ylabel("torque (N m)")
    bottom.set_xlabel("time (s)")
    _finish(fig, (top, bottom), path)


#: Most entries of theta_hat one plot shows (an adaptive run of ``--adapt base`` has 13 per joint).
MAX_ESTIMATES = 10


def adaptive_run(result, fixed, truth: dict, robot: str, path: Path) -> None:
    """An adaptive run as a PNG: the worst |e_i| against time beside ``fixed``'s (the same run
    under ct_pd), on a log scale, and the entries of theta_hat that adapted against time,
    each with the plant's true value (``truth``: {name: value}) dashed in its colour."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    top.semilogy(fixed.t, np.abs(fixed.block("e")).max(axis=1), color="0.5", label="ct_pd, the model fixed")
    top.semilogy(result.t, np.abs(result.block("e")).max(axis=1), color="C0", label="the adaptive law")
    top.set_ylabel("worst |e_i| (rad)")
    top.set_title(f"{robot}: tracking with the model estimated on line")
    for k, name in enumerate(result.adapted[:MAX_ESTIMATES]):
        colour = f"C{k % 10}"
        bottom.plot(result.t, result.theta_hat(name), color=colour, label=f"theta_hat.{name}")
        if name in truth:
            bottom.axhline(truth[name], color=colour, linestyle="--", linewidth=0.8)
    bottom.set_ylabel("estimate (SI units of each entry)\ndashed: the plant's")
    bottom.set_xlabel("time (s)")
    _finish(fig, (top, bottom), path)


def task_path_and_errors(result, robot: str, path: Path) -> None:
    """A task-space run as a PNG: the tip's path and its reference in 3-D (m), and the
    task errors against time, position (m) and rotation vector (rad) of Rr R^T."""
    x, xr, ex = result.block("x"), result.block("xr"), result.block("ex")
    fig = plt.figure(figsize=(11, 5))
    space = fig.add_subplot(1, 2, 1, projection="3d")
    space.plot(xr[:, 0], xr[:, 1], xr[:, 2], "--", color="0.5", label="reference")
    space.plot(x[:, 0], x[:, 1], x[:, 2], color="C0", label="tip")
    # one scale on all three axes, so a flat circle looks flat (matplotlib would stretch
    # a 1e-13 spread in z to the full height)
    points = np.vstack([x[:, :3], xr[:, :3]])
    centre = 0.5 * (points.max(axis=0) + points.min(axis=0))
    half = max(0.5 * float((points.max(axis=0) - points.min(axis=0)).max()), 1e-3)
    space.set_xlim(centre[0] - half, centre[0] + half)
    space.set_ylim(centre[1] - half, centre[1] + half)
    space.set_zlim(centre[2] - half, centre[2] + half)
    space.set_xlabel("x (m)")
    space.set_ylabel("y (m)")
    space.set_zlabel("z (m)")
    space.set_title(f"{robot}: path of the tip")
    space.legend(loc="upper right")
    position = fig.add_subplot(2, 2, 2)
    rotation = fig.add_subplot(2, 2, 4, sharex=position)
    for k, name in enumerate(("x", "y", "z")):
        position.plot(result.t, ex[:, k], label=f"e_{name}")
        rotation.plot(result.t, ex[:, 3 + k], label=f"e_r{name}")
    position.set_ylabel("position error (m)")
    rotation.set_ylabel("rotation error (rad)")
    rotation.set_xlabel("time (s)")
    _finish(fig, (position, rotation), path)


def _finish(fig, panels, path: Path) -> None:
    """Grid and legend on every panel, then the figure as a PNG without the matplotlib
    version in its metadata (so the file is the same for the same run)."""
    for axes in panels:
        axes.grid(True, alpha=0.3)
        axes.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png", metadata={"Software": None})
    plt.close(fig)
