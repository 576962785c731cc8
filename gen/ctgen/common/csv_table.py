"""Common, CSV table: the one reader of every CSV input, read as untrusted input.

``ctgen identify`` reads its DATA.csv and ``--validate`` file with it
(ctgen.identify.identification), every closed-loop run on a sampled reference
(``ctgen simulate --trajectory csv --trajectory-file``) its trajectory
(ctgen.simulate.reference_csv). The rules, one set for every file:

- The file is read by :func:`ctgen.common.files.read_input`: at most MAX_FILE_MB, a FIFO
  without a writer reads as empty, a device is refused.
- UTF-8 text; a leading byte order mark is allowed (a spreadsheet's "CSV UTF-8" export
  starts with one); lines end in ``\\n`` or ``\\r\\n``, and a carriage return anywhere
  else is refused (readers disagree on whether it ends a line).
- Line 1 is the header row, at most MAX_HEADER_BYTES: column names separated by commas
  (CSV, so a name may be double-quoted, as R's ``write.csv`` writes it), each compared with
  its surrounding white space stripped and never used otherwise. A name appears once.
- The columns the caller requires must all be there; an optional group of columns (the
  velocities ``dq1..dqn``, say) is read when all of it is there and refused when only part
  is; every other column is ignored: its fields count, their text is never read.
- Every following line, at most MAX_LINES of them, is a row with exactly the header's number
  of fields, separated by commas and never quoted (a number needs no quotes), or blank
  (nothing but spaces and tabs), which is skipped.
- A value of a column read is a plain ASCII decimal number: an optional sign, digits with
  an optional fraction, an optional exponent, spaces or tabs around (what C's strtod
  reads, less its hex and words). Not ``1_000`` (Python's float reads 1000), not a
  non-ASCII digit (float reads the Arabic-Indic U+0663 as 3), not ``0x10``, ``nan`` or
  ``inf``; finite and at most MAX_VALUE in magnitude. A line starting with ``#`` is no
  comment (numpy's ``loadtxt`` would drop it): it is a row like any other, and ``#0.1`` is
  no number.

Every problem is a :class:`ctgen.common.errors.SpecError` of one line naming the file,
``line L`` or ``line L, column NAME``, and the problem.

The body is checked by one compiled regular expression over the whole file and parsed by
numpy's ``loadtxt``, both in C; Python looks only at the first bad line, to name its
problem. 100 000 rows of 15 columns take about 0.4 s.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ctgen.common import files
from ctgen.common.errors import SpecError
from ctgen.common.text import quoted, shown

#: Largest file read (MB): a 7-joint arm at 1 kHz for an hour, with velocities, is about
#: 400 MB of text.
MAX_FILE_MB = 500.0
#: Longest header row (bytes): 1000 columns of 100-character names. A longer one is no log
#: of an arm, and a name past the csv module's field limit (131072) would be its error.
MAX_HEADER_BYTES = 100_000
#: Most lines after the header: an hour at 1 kHz is 3.6 million; a bound on the memory of
#: the parsed table, since 500 MB of short rows could be 35 million.
MAX_LINES = 5_000_000
#: Largest magnitude of a value: the bound of every simulation value (docs/security.md).
MAX_VALUE = 1e12

_BYTE_ORDER_MARK = b"\xef\xbb\xbf"
#: A value of a column read (module docstring), possessive throughout: a valid field never
#: needs backtracking, and without it the match stays linear on a hostile one.
_NUMBER = rb"[ \t]*+[+-]?+(?:[0-9]++(?:\.[0-9]*+)?+|\.[0-9]++)(?:[eE][+-]?+[0-9]++)?+[ \t]*+"
#: A field of an ignored column: any text but the separator and line ends.
_IGNORED = rb"[^,\r\n]*+"
#: What float() reads as NaN or an infinity: refused as a value that is not finite, which
#: says more than "not a number".
_NON_FINITE = re.compile(rb"[ \t]*[+-]?(?:nan|inf|infinity)[ \t]*", re.IGNORECASE)
_INDEXED = re.compile(r"(.*?)([0-9]+)")


@dataclass(frozen=True)
class Table:
    """The numeric columns read from a CSV file (:func:`read_table`).

    Attributes
    ----------
    source : str
        The file, for messages.
    header : tuple of str
        Every column's name in the file's order, white space stripped.
    names : tuple of str
        The columns read: the required ones, then every optional group present.
    values : numpy.ndarray, shape (N, len(names))
        Their values, one row per data row (units the caller's).
    lines : numpy.ndarray of int, shape (N,)
        The file's line of each row (the header is line 1; blank lines are not rows).
    """

    source: str
    header: tuple
    names: tuple
    values: np.ndarray
    lines: np.ndarray

    @property
    def rows(self) -> int:
        return self.values.shape[0]

    def column(self, name: str) -> np.ndarray:
        """The values of column ``name``, shape (N,)."""
        return self.values[:, self.names.index(name)]

    def block(self, names: Sequence[str]) -> np.ndarray:
        """The values of columns ``names`` side by side, shape (N, len(names))."""
        return self.values[:, [self.names.index(name) for name in names]]

    def where(self, row: int, name: str) -> str:
        """The field of a message about ``row``'s value of ``name``: ``line L, column NAME``."""
        return f"line {int(self.lines[row])}, column {shown(name)}"


def read_table(path: Path | str, what: str, required: Sequence[str],
               optional_groups: Sequence[Sequence[str]] = ()) -> Table:
    """Read the CSV file at ``path`` by the rules of the module docstring.

    Parameters
    ----------
    path : Path or str
    what : str
        What the file is, for messages ("the data", "the trajectory").
    required : sequence of str
        The columns that must be there (at least one).
    optional_groups : sequence of sequence of str
        Columns read only together: each group when all of it is there.

    Returns
    -------
    Table
        ``names`` the required columns, then the groups present, in the order given.

    Raises
    ------
    SpecError
        Naming the file, the line (and the column) and the problem.
    """
    if not required:
        raise ValueError("read_table needs at least one required column")  # else an empty line is a row
    source = str(path)
    data = _text_bytes(files.read_input(path, what, MAX_FILE_MB), source)
    if not data:
        raise SpecError(source, "", "empty file (expected a header row and samples)")
    header, body = _header(data, source)
    names = _columns_read(header, required, optional_groups, source, what)
    position = {name: i for i, name in enumerate(header)}
    read = [position[name] for name in names]
    checked = frozenset(read)
    rows, lines = _valid_rows(data[body:], header, checked, source)
    values = _parsed(rows, read, lines.size)
    out_of_range = np.flatnonzero(~np.all(np.abs(values) <= MAX_VALUE, axis=1))  # inf: a number past 1.8e308
    if out_of_range.size:
        row = int(out_of_range[0])
        raise _row_error(source, int(lines[row]), _nth_line(rows, row), header, checked)
    return Table(source, header, tuple(names), values, lines)


def _text_bytes(data: bytes, source: str) -> bytes:
    """``data`` checked to be UTF-8, without its byte order mark, ``\\r\\n`` as ``\\n``.

    The bytes, not the decoded text, are what is read on: the numbers are ASCII, and a
    500 MB file then costs its bytes once, not again as a string.
    """
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise SpecError(source, f"line {line}", f"not UTF-8 text (byte 0x{data[exc.start]:02x})") from None
    if data.startswith(_BYTE_ORDER_MARK):
        data = data[len(_BYTE_ORDER_MARK):]
    return data.replace(b"\r\n", b"\n") if b"\r" in data else data


def _header(data: bytes, source: str) -> tuple[tuple, int]:
    """The header's column names and the offset of the line after it."""
    end = data.find(b"\n", 0, MAX_HEADER_BYTES + 1)
    if end < 0:
        if len(data) > MAX_HEADER_BYTES:
            raise SpecError(source, "line 1", f"the header row is longer than {MAX_HEADER_BYTES} bytes")
        end = len(data)
    try:
        (names,) = csv.reader([data[:end].decode("utf-8")], strict=True)
    except csv.Error as exc:
        raise SpecError(source, "line 1", f"malformed CSV header: {exc}") from None
    header = tuple(name.strip() for name in names)
    first = {}
    for i, name in enumerate(header):
        if name in first:
            raise SpecError(source, f"line 1, column {i + 1}",
                            f"column {quoted(name)} appears twice (also column {first[name] + 1})")
        first[name] = i
    return header, end + 1


def _columns_read(header: tuple, required: Sequence[str], optional_groups: Sequence[Sequence[str]],
                  source: str, what: str) -> list:
    """The names of the columns to read: every required one, then each optional group present."""
    present = set(header)
    needs = described(required) + "".join(f"; {described(group)} optional" for group in optional_groups)
    for name in required:
        if name not in present:
            raise SpecError(source, "line 1", f"missing column {quoted(name)} ({what} needs {needs})")
    names = list(required)
    for group in optional_groups:
        found = [name for name in group if name in present]
        if found and len(found) < len(group):
            missing = next(name for name in group if name not in present)
            raise SpecError(source, "line 1", f"missing column {quoted(missing)}: {described(group)} are read "
                                              f"all together or not at all, and the header has {quoted(found[0])}")
        if found:
            names += group
    return names


def described(names: Sequence[str]) -> str:
    """Column names for a message, runs of one prefix and consecutive numbers as a range:
    ``["t", "q1", "q2", "q3"]`` is ``"t, q1..q3"``."""
    runs = []  # [prefix, first number, last number, name]
    for name in names:
        indexed = _INDEXED.fullmatch(name)
        number = int(indexed[2]) if indexed else None
        if runs and indexed and runs[-1][0] == indexed[1] and runs[-1][2] is not None and runs[-1][2] + 1 == number:
            runs[-1][2] = number
        else:
            runs.append([indexed[1] if indexed else None, number, number, name])
    return ", ".join(name if first == last else f"{prefix}{first}..{prefix}{last}"
                     for prefix, first, last, name in runs)


def _valid_rows(body: bytes, header: tuple, read: frozenset, source: str) -> tuple[bytes, np.ndarray]:
    """The rows of ``body`` (the lines after the header), blank lines dropped, and the
    file's line of each, shape (N,); the first line that breaks a rule is refused."""
    if _count_lines(body) > MAX_LINES:
        raise SpecError(source, f"line {MAX_LINES + 2}", f"more than {MAX_LINES} lines after the header")
    row = _row_pattern(len(header), read)
    lines = None  # while no line is blank, row k is line k + 2
    bad = _first_bad_line(body, row)
    if bad is not None and _is_blank(_line_from(body, bad)):
        body, lines = _without_blank_lines(body)  # rare: only now is the file split into lines
        bad = _first_bad_line(body, row)
    if lines is None:
        lines = np.arange(2, 2 + _count_lines(body))
    if bad is not None:
        raise _row_error(source, int(lines[body.count(b"\n", 0, bad)]), _line_from(body, bad), header, read)
    return body, lines


def _row_pattern(fields: int, read: frozenset) -> re.Pattern:
    """A row of ``fields`` fields, those at the positions ``read`` numbers; runs of one kind
    of field as a counted repeat, so the pattern's size is that of the columns read, not
    the header's."""
    kinds = [_NUMBER if i in read else _IGNORED for i in range(fields)]
    runs = []
    for kind in kinds:
        if runs and runs[-1][0] is kind:
            runs[-1][1] += 1
        else:
            runs.append([kind, 1])
    return re.compile(b",".join(kind if count == 1 else kind + b"(?:," + kind + b"){%d}" % (count - 1)
                                for kind, count in runs))


def _first_bad_line(body: bytes, row: re.Pattern) -> int | None:
    """The offset of the first line of ``body`` that is not a ``row``, or None."""
    rows = re.compile(b"(?:(?:" + row.pattern + b")\n)*+")  # possessive: no backtracking state per row
    end = rows.match(body).end()
    if end == len(body) or row.fullmatch(body, end):  # the last line may have no line end
        return None
    return end


def _is_blank(line: bytes) -> bool:
    return not line.strip(b" \t")


def _line_from(body: bytes, start: int) -> bytes:
    """The line of ``body`` that starts at offset ``start``, without its line end."""
    end = body.find(b"\n", start)
    return body[start:] if end < 0 else body[start:end]


def _nth_line(body: bytes, index: int) -> bytes:
    """Line ``index`` (from 0) of ``body``."""
    return _line_from(body, re.compile(rb"(?:[^\n]*+\n){%d}" % index).match(body).end())


def _count_lines(body: bytes) -> int:
    return body.count(b"\n") + (1 if body and not body.endswith(b"\n") else 0)


def _without_blank_lines(body: bytes) -> tuple[bytes, np.ndarray]:
    """``body`` without its blank lines, and the file's line of each line kept."""
    split = body.split(b"\n")
    kept = [i for i, line in enumerate(split) if not _is_blank(line)]
    return b"\n".join(split[i] for i in kept), np.array(kept, dtype=np.int64) + 2


def _parsed(rows: bytes, read: list, count: int) -> np.ndarray:
    """The columns at positions ``read`` of ``count`` checked rows, shape (count, len(read))."""
    if count == 0:
        return np.empty((0, len(read)))
    # comments=None: numpy's default would drop a "#" line. A stream decoded in chunks, where
    # a StringIO would hold the whole body again at 4 bytes a character; as Latin-1, a
    # quarter faster than UTF-8 and the same for the ASCII numbers read (the other fields'
    # text, UTF-8 already checked, is never looked at).
    stream = io.TextIOWrapper(io.BytesIO(rows), encoding="latin-1", newline="\n")
    return np.loadtxt(stream, delimiter=",", usecols=read, comments=None, quotechar=None, ndmin=2, dtype=float)


def _row_error(source: str, line: int, text: bytes, header: tuple, read: frozenset) -> SpecError:
    """What is wrong with ``text``, line ``line`` of the file: its number of fields, or its
    first field that breaks its column's rule."""
    fields = text.split(b",")
    if len(fields) != len(header):
        return SpecError(source, f"line {line}", f"has {len(fields)} fields, the header {len(header)}")
    for i, (name, field) in enumerate(zip(header, fields)):
        problem = _value_problem(field) if i in read else _ignored_problem(field)
        if problem:
            return SpecError(source, f"line {line}, column {shown(name)}", problem)
    return SpecError(source, f"line {line}", "is not a row of the header's fields")  # not reached


def _value_problem(field: bytes) -> str | None:
    """Why ``field`` is not a value of a column read, or None."""
    text = field.decode("utf-8").strip()
    if re.fullmatch(_NUMBER, field):
        value = float(field)
        if math.isfinite(value) and abs(value) <= MAX_VALUE:
            return None
    elif not _NON_FINITE.fullmatch(field):
        return f"not a number: {quoted(text, 40)}"
    return f"must be a finite number of magnitude at most {MAX_VALUE:g}, got {quoted(text, 40)}"


def _ignored_problem(field: bytes) -> str | None:
    return "holds a carriage return (U+000D) that ends no line" if b"\r" in field else None
