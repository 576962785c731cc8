"""Common, run log: a logged closed-loop run as ctgen_sim writes it (the CSV of ``ctgen
simulate``; columns in docs/contracts.md, "CSV columns"), read back.

Here, beneath every stage, because the simulator (ctgen.simulate) and the cross builds that
compare a target's run with the host's (ctgen.build.targets) both read it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SimulationResult:
    """Logged closed-loop run: one row per logged step, columns as in docs/contracts.md, "CSV columns"."""

    columns: tuple
    data: np.ndarray
    csv_text: str
    #: The options the run ran with, once prepared (ctgen.simulate.options.SimulationOptions:
    #: a task run's posture, an adaptive run's Gamma and bounds, a robust run's rho filled in);
    #: None for a log read back from text alone.
    prepared: object = None

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]

    def block(self, prefix: str) -> np.ndarray:
        """All joints of one quantity, shape (rows, nq): ``block("e")`` is e1..en; of a task
        quantity (``x``, ``xr``, ``ex``), shape (rows, 6)."""
        n = 6 if prefix in ("x", "xr", "ex") else sum(1 for c in self.columns if c.startswith("tau"))
        return np.column_stack([self.column(f"{prefix}{i + 1}") for i in range(n)])

    @property
    def task(self) -> bool:
        """Whether the run logged the task columns x, xr, ex."""
        return "x1" in self.columns

    @property
    def adapted(self) -> list[str]:
        """The entries of theta_hat an adaptive run logged (those that adapted): ``m6``, ..."""
        return [c.removeprefix("theta_hat.") for c in self.columns if c.startswith("theta_hat.")]

    def theta_hat(self, name: str) -> np.ndarray:
        """An adaptive run's estimate of the standard parameter ``name`` (``m6``) over time."""
        return self.column(f"theta_hat.{name}")

    @property
    def t(self) -> np.ndarray:
        return self.column("t")


def parse_csv(text: str) -> SimulationResult:
    lines = text.strip().splitlines()
    columns = tuple(lines[0].split(","))
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    return SimulationResult(columns, data.reshape(-1, len(columns)), text)
