"""Run, plot: a closed-loop run's tracking errors and torques, like the textbook's figures."""

from __future__ import annotations

from pathlib import Path

import matplotlib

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
    for axes in (top, bottom):
        axes.grid(True, alpha=0.3)
        axes.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png", metadata={"Software": None})
    plt.close(fig)
