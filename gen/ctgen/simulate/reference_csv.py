"""Simulate, reference CSV: a reference trajectory given as samples (``simulate --trajectory csv
--trajectory-file F``), read and validated as untrusted input.

The file is a CSV with a header row naming the columns ``t``, ``qr<i>``, ``dqr<i>``,
``ddqr<i>`` (i = 1..n, any order; other columns are ignored, so a file ``ctgen excite``
wrote, or any log with these columns, will do), then one row per sample: finite numbers,
``t`` strictly increasing (s, rad, rad/s, rad/s^2). Every problem is one line naming the
file, the line and the column. The samples reach ctgen_sim as a normalised table on its
standard input, which interpolates them (quintic Hermite: runtime_c/trajectory.c).
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass

import numpy as np

from ctgen.common import files
from ctgen.common.errors import SpecError
from ctgen.common.text import quoted, shown

#: Largest file read (MB): a 7-joint arm at 1 kHz for an hour is about 300 MB of text.
MAX_FILE_MB = 500.0
#: Most samples (rows after the header) a file may have.
MAX_SAMPLES = 5_000_000
#: Fewest samples: one interval to interpolate over.
MIN_SAMPLES = 2
#: Largest magnitude of a sample's value: the bound of every other simulate option.
MAX_VALUE = 1e12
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
        Naming the file, the line and column, and the problem: unreadable, too large, not
        UTF-8, a missing, duplicated or extra-joint column, a short row, a value that is not
        a finite number in range, a time that does not increase, too few or too many samples.
    """
    data = files.read_input(path, "the trajectory", MAX_FILE_MB)
    try:
        # utf-8-sig: a spreadsheet's "CSV UTF-8" starts with a byte order mark, which
        # would otherwise become part of the first column's name.
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise SpecError(path, "", "not UTF-8 text") from None
    return parse(text, path, nq)


def _columns(header: list, source: str, nq: int) -> dict:
    """``{column name: index}`` of the columns used, checked against ``nq`` joints."""
    index = {}
    for i, name in enumerate(header):
        name = name.strip()
        if name in index:
            raise SpecError(source, f"line 1, column {i + 1}", f"column {quoted(shown(name))} appears twice")
        index[name] = i
    if "t" not in index:
        raise SpecError(source, "line 1", "missing column 't' (the header names t, qr<i>, dqr<i>, ddqr<i>)")
    joints = [int(m.group(2)) for m in map(_JOINT_COLUMN.fullmatch, index) if m]
    if joints and max(joints) > nq:
        raise SpecError(source, "line 1", f"has columns for joint {max(joints)}, but the arm has {nq} joints")
    for group in GROUPS:
        for i in range(1, nq + 1):
            if f"{group}{i}" not in index:
                raise SpecError(source, "line 1", f"missing column {group}{i} (an arm of {nq} joints needs "
                                                  f"t, qr1..qr{nq}, dqr1..dqr{nq}, ddqr1..ddqr{nq})")
    return index


#: A sample's number: decimal, optional exponent (what ctgen_sim's strtod reads too), or a
#: word float() takes (nan, inf), refused below as not finite; not float()'s "1_000".
_NUMBER = re.compile(r"\s*[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\s*|\s*[+-]?[A-Za-z]+\s*")


def _number(text: str, source: str, line: int, column: str) -> float:
    try:
        if not _NUMBER.fullmatch(text):
            raise ValueError(text)
        value = float(text)
    except ValueError:
        raise SpecError(source, f"line {line}, column {column}", f"not a number: {quoted(text.strip(), 40)}") from None
    if not math.isfinite(value) or abs(value) > MAX_VALUE:
        raise SpecError(source, f"line {line}, column {column}",
                        f"must be a finite number of magnitude at most {MAX_VALUE:g}, got {quoted(text.strip(), 40)}")
    return value


def parse(text: str, source: str, nq: int) -> ReferenceSamples:
    """Validate the text of a reference CSV (see :func:`read`)."""
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader)
    except StopIteration:
        raise SpecError(source, "", "empty file (expected a header row and samples)") from None
    except csv.Error as exc:
        raise SpecError(source, "line 1", f"malformed CSV: {exc}") from None
    index = _columns(header, source, nq)
    names = ["t", *(f"{g}{i + 1}" for g in GROUPS for i in range(nq))]
    wanted = [index[name] for name in names]
    rows = []
    try:
        for row in reader:
            line = reader.line_num
            if not row or all(not cell.strip() for cell in row):
                continue  # a blank line, such as a trailing one
            if len(row) != len(header):
                raise SpecError(source, f"line {line}", f"has {len(row)} fields, the header {len(header)}")
            if len(rows) >= MAX_SAMPLES:
                raise SpecError(source, f"line {line}", f"more than {MAX_SAMPLES} samples")
            values = [_number(row[i], source, line, name) for i, name in zip(wanted, names)]
            if rows and not values[0] > rows[-1][0]:
                raise SpecError(source, f"line {line}, column t",
                                f"t = {values[0]!r} does not increase (the previous sample's is {rows[-1][0]!r})")
            rows.append(values)
    except csv.Error as exc:
        raise SpecError(source, f"line {reader.line_num}", f"malformed CSV: {exc}") from None
    if len(rows) < MIN_SAMPLES:
        raise SpecError(source, "", f"has {len(rows)} samples; a trajectory needs at least {MIN_SAMPLES}")
    table = np.array(rows, dtype=float)
    return ReferenceSamples(table[:, 0], table[:, 1:1 + nq], table[:, 1 + nq:1 + 2 * nq], table[:, 1 + 2 * nq:])
