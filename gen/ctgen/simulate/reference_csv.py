"""Simulate, reference CSV: a reference trajectory given as samples (``simulate --trajectory csv
--trajectory-file F``), read and validated as untrusted input.

The file is a CSV with a header row naming the columns ``t``, ``qr<i>``, ``dqr<i>``,
``ddqr<i>`` (i = 1..n, any order; other columns are ignored, so a file ``ctgen excite``
wrote, or any log with these columns, will do), then one row per sample (s, rad, rad/s,
rad/s^2), read by the rules of every CSV input (:mod:`ctgen.common.csv_table`: UTF-8,
each column once, rows of the header's length, finite plain decimal numbers in range, a
bounded number of lines). Here besides: no column for a joint the arm does not have,
``t`` strictly increasing, at least MIN_SAMPLES samples, no interval whose change asks for
an acceleration above MAX_RATE. Every problem is one line naming
the file, the line and the column. The samples reach ctgen_sim as a normalised
table on its standard input, which interpolates them (quintic Hermite: runtime_c/trajectory.c).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ctgen.common import csv_table
from ctgen.common.errors import SpecError

#: Fewest samples: one interval to interpolate over. The most is csv_table.MAX_LINES.
MIN_SAMPLES = 2
#: Largest acceleration an interval may imply (rad/s^2 or m/s^2, :func:`interval_problem`),
#: the bound of every value of a run.
MAX_RATE = csv_table.MAX_VALUE
GROUPS = ("qr", "dqr", "ddqr")
_JOINT_COLUMN = re.compile(r"(qr|dqr|ddqr)([1-9][0-9]*)")


@dataclass(frozen=True)
class ReferenceSamples:
    """A reference trajectory as samples.

    Attributes
    ----------
    t : numpy.ndarray, shape (n,)
        Sample times (s), strictly increasing.
    qr, dqr, ddqr : numpy.ndarray, shape (n, nq)
        Position (rad or m), velocity and acceleration of each joint at each sample.
    """

    t: np.ndarray
    qr: np.ndarray
    dqr: np.ndarray
    ddqr: np.ndarray

    @property
    def nq(self) -> int:
        return self.qr.shape[1]

    @property
    def end(self) -> float:
        return float(self.t[-1])

    def table_text(self) -> str:
        """The table ctgen_sim reads (``--traj csv``): header ``t,qr1..,dqr1..,ddqr1..`` and
        round-trip numbers, columns in that order."""
        n = self.nq
        header = ",".join(["t", *(f"{g}{i + 1}" for g in GROUPS for i in range(n))])
        rows = np.column_stack([self.t, self.qr, self.dqr, self.ddqr])
        return header + "\n" + "".join(",".join(map(repr, map(float, row))) + "\n" for row in rows)


def read(path: str, nq: int) -> ReferenceSamples:
    """Read and validate the reference CSV at ``path`` for an arm of ``nq`` joints.

    Raises
    ------
    SpecError
        Naming the file, the line and column, and the problem: what breaks the rules of a
        CSV input (:mod:`ctgen.common.csv_table`), a column for a joint the arm does not
        have, a time that does not increase, too few samples.
    """
    names = {group: [f"{group}{i + 1}" for i in range(nq)] for group in GROUPS}
    table = csv_table.read_table(path, "the trajectory", ["t", *(name for group in GROUPS for name in names[group])])
    joints = [int(found[2]) for found in map(_JOINT_COLUMN.fullmatch, table.header) if found]
    if joints and max(joints) > nq:
        raise SpecError(path, "line 1", f"has columns for joint {max(joints)}, but the arm has {nq} joints")
    t = table.column("t")
    late = np.flatnonzero(~(np.diff(t) > 0))
    if late.size:
        row = int(late[0]) + 1
        raise SpecError(path, table.where(row, "t"),
                        f"t = {float(t[row])!r} does not increase (the previous sample's is {float(t[row - 1])!r})")
    if table.rows < MIN_SAMPLES:
        raise SpecError(path, "", f"has {table.rows} samples; a trajectory needs at least {MIN_SAMPLES}")
    samples = ReferenceSamples(t, *(table.block(names[group]) for group in GROUPS))
    problem = interval_problem(samples)
    if problem:
        row, column, text = problem
        raise SpecError(path, table.where(row, column), text)
    return samples


def interval_problem(samples: ReferenceSamples) -> tuple[int, str, str] | None:
    """(row, column, problem) of the first interval whose samples ask the interpolation for
    more than MAX_RATE: a change of qr over h implies an acceleration of about |dqr| / h^2,
    of dqr one of |ddqr| / h (a jump of 1e12 rad between samples 2e-17 s apart gave
    torques of 1e54 and exit status 0); None when every interval is within it."""
    h = np.diff(samples.t)[:, None]
    for group, step, power in (("qr", samples.qr, 2), ("dqr", samples.dqr, 1)):
        rate = np.abs(np.diff(step, axis=0)) / h ** power
        bad = np.argwhere(~(rate <= MAX_RATE))
        if bad.size:
            k, joint = (int(v) for v in bad[0])
            return (k + 1, f"{group}{joint + 1}",
                    f"changes by {float(step[k + 1, joint] - step[k, joint]):.6g} in {float(h[k, 0]):.3g} s from the "
                    f"previous sample, an acceleration of {float(rate[k, joint]):.3g} (at most {MAX_RATE:g} per s^2): "
                    "the samples are too close for the jump")
    return None
