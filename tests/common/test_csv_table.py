"""Common, CSV table (gen/ctgen/common/csv_table.py): one reader and one set of rules for
every CSV input (issue 23: identify took a second tau1, 1_000, an Arabic-Indic digit, a
"#" line dropped as a comment and rows with extra fields, and refused a byte order mark the
trajectory reader took). Every rule is a test here, on the reader and on both of its
callers, ``ctgen identify``'s data and ``simulate``'s reference trajectory; every problem
is one line naming the file, the line and column (docs/contracts.md, "Bad input")."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ctgen.common import csv_table
from ctgen.common.errors import SpecError
from ctgen.identify import identification
from ctgen.simulate import reference_csv

REQUIRED = ["t", "a1", "a2"]
GROUP = ["b1", "b2"]
HEADER = "t,a1,x,a2\n"


def _read(path):
    return csv_table.read_table(path, "the test file", REQUIRED, [GROUP])


def _file(tmp_path, content, name="in.csv"):
    path = tmp_path / name
    if isinstance(content, str):
        content = content.encode()
    path.write_bytes(content)
    return path


def test_columns_are_read_by_name_and_the_others_ignored(tmp_path):
    table = _read(_file(tmp_path, "a2, x ,t,a1\n2,any text: é,0,1\n-2.5e3,, +.5,3.\n"))
    assert table.header == ("a2", "x", "t", "a1") and table.names == ("t", "a1", "a2")
    np.testing.assert_array_equal(table.values, [[0, 1, 2], [0.5, 3, -2500]])
    np.testing.assert_array_equal(table.block(["a2", "t"]), [[2, 0], [-2500, 0.5]])
    assert table.lines.tolist() == [2, 3] and table.where(1, "a2") == "line 3, column a2"


def test_an_optional_group_is_read_when_all_of_it_is_there(tmp_path):
    table = _read(_file(tmp_path, "t,a1,a2,b2,b1\n0,1,2,4,3\n"))
    assert table.names == ("t", "a1", "a2", "b1", "b2") and table.block(GROUP).tolist() == [[3, 4]]


def test_values_are_read_exactly(tmp_path):
    values = np.random.default_rng(1).normal(scale=1e3, size=(50, 3))
    path = _file(tmp_path, "t,a1,a2\n" + "".join(",".join(map(repr, map(float, row))) + "\n" for row in values))
    np.testing.assert_array_equal(_read(path).values, values)


def test_blank_lines_are_skipped_and_rows_keep_their_lines(tmp_path):
    table = _read(_file(tmp_path, HEADER + "\n0,1,a,2\n \t\n\n0.1,2,b,3\n\n"))
    assert table.values.tolist() == [[0, 1, 2], [0.1, 2, 3]] and table.lines.tolist() == [3, 6]
    with pytest.raises(SpecError, match=r"in.csv: line 5, column a2: not a number: 'z'$"):
        _read(_file(tmp_path, HEADER + "\n0,1,a,2\n\n0,1,a,z\n"))


def test_a_byte_order_mark_crlf_and_a_quoted_header_are_read(tmp_path):
    """A spreadsheet's "CSV UTF-8" (BOM, CRLF) and R's write.csv (quoted names)."""
    plain = _read(_file(tmp_path, HEADER + "0,1,a,2\n0.1,2,b,3", "plain.csv"))
    excel = _read(_file(tmp_path, b"\xef\xbb\xbf" + (HEADER + "0,1,a,2\n0.1,2,b,3\n").replace("\n", "\r\n").encode(),
                        "excel.csv"))
    r = _read(_file(tmp_path, '"t","a1","x","a2"\n0,1,"a",2\n0.1,2,"b",3\n', "r.csv"))
    for table in (excel, r):
        np.testing.assert_array_equal(table.values, plain.values)


def test_a_header_alone_is_an_empty_table(tmp_path):
    table = _read(_file(tmp_path, HEADER))
    assert table.values.shape == (0, 3) and table.lines.shape == (0,)


#: (file content, the message after "FILE: "), each a rule the old readers did not both keep.
BAD = [
    (b"", "empty file (expected a header row and samples)"),
    ("t,a1,a1,a2\n0,1,2,3\n", "line 1, column 3: column 'a1' appears twice (also column 2)"),
    ("t,a2\n0,1\n", "line 1: missing column 'a1' (the test file needs t, a1..a2; b1..b2 optional)"),
    ("t,a1,a2,b1\n0,1,2,3\n", "line 1: missing column 'b2': b1..b2 are read all together or not at all, and the "
                              "header has 'b1'"),
    ('"t,a1,a2\n', "line 1: malformed CSV header: unexpected end of data"),
    ("t,a1,a2," + "x" * 100_000 + "\n", "line 1: the header row is longer than 100000 bytes"),
    (HEADER + "0,1,a,2\n0,1_000,a,2\n", "line 3, column a1: not a number: '1_000'"),
    (HEADER + "0,\u0663,a,2\n", "line 2, column a1: not a number: '\u0663'"),
    (HEADER + "0,1,a,2\n#0,1,a,2\n", "line 3, column t: not a number: '#0'"),
    (HEADER + "0,1,a,2,3\n", "line 2: has 5 fields, the header 4"),
    (HEADER + "0,1,a\n", "line 2: has 3 fields, the header 4"),
    (HEADER + "0,0x10,a,2\n", "line 2, column a1: not a number: '0x10'"),
    (HEADER + "0,,a,2\n", "line 2, column a1: not a number: ''"),
    (HEADER + '0,"1",a,2\n', "line 2, column a1: not a number: '\"1\"'"),
    (HEADER + "0,1,a,nan\n", "line 2, column a2: must be a finite number of magnitude at most 1e+12, got 'nan'"),
    (HEADER + "0,1,a,-inf\n", "line 2, column a2: must be a finite number of magnitude at most 1e+12, got '-inf'"),
    (HEADER + "0,1,a,2\n0,1,a,1e13\n", "line 3, column a2: must be a finite number of magnitude at most 1e+12, got "
                                       "'1e13'"),
    (HEADER + "\n0,1,a,1e400\n", "line 3, column a2: must be a finite number of magnitude at most 1e+12, got "
                                 "'1e400'"),
    (HEADER + "0,1,a\rb,2\n", "line 2, column x: holds a carriage return (U+000D) that ends no line"),
    (HEADER.encode() + b"0,1,\xff,2\n", "line 2: not UTF-8 text (byte 0xff)"),
]


@pytest.mark.parametrize("content, message", BAD)
def test_every_broken_rule_is_one_line_naming_line_and_column(tmp_path, content, message):
    path = _file(tmp_path, content)
    with pytest.raises(SpecError) as raised:
        _read(path)
    assert str(raised.value) == f"{path}: {message}"


def test_a_file_of_too_many_lines_is_refused_before_it_is_checked(tmp_path, monkeypatch):
    monkeypatch.setattr(csv_table, "MAX_LINES", 3)
    assert _read(_file(tmp_path, HEADER + "0,1,a,2\n" * 3)).rows == 3
    with pytest.raises(SpecError, match=r"line 5: more than 3 lines after the header$"):
        _read(_file(tmp_path, HEADER + "0,1,a,2\n" * 3 + "not even a row"))


def test_the_input_limits_of_every_file_hold(tmp_path):
    """Through files.read_input: a device is refused, a FIFO with no writer is empty."""
    with pytest.raises(SpecError, match="cannot read the test file: not a regular file or a pipe"):
        _read("/dev/zero")
    os.mkfifo(tmp_path / "fifo")
    with pytest.raises(SpecError, match="fifo: empty file"):
        _read(tmp_path / "fifo")


@settings(max_examples=300, deadline=None)
@given(field=st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                       st.text(alphabet=st.characters(blacklist_characters=",\n"), max_size=12),
                       st.from_regex(r"\A[ \t]?[+-]?[0-9_]{0,4}\.?[0-9]{0,3}([eE][+-]?[0-9]{1,3})?[ \t]?\Z")))
def test_a_value_is_a_plain_decimal_number_in_range_or_one_line(tmp_path_factory, field):
    """Whatever the field, the value read is float()'s, and only for an ASCII decimal number
    in range; anything else is one line naming line 2, column a1."""
    path = tmp_path_factory.getbasetemp() / "csv_table_value.csv"
    path.write_text(f"t,a1,a2\n0,{field},0\n", encoding="utf-8", newline="")
    stripped = field.strip(" \t")
    plain = bool(stripped) and set(stripped) <= set("0123456789+-.eE")
    try:
        value = float(stripped) if plain else None
    except ValueError:
        value = None
    try:
        table = _read(path)
    except SpecError as error:
        assert "\n" not in str(error) and str(error).startswith(f"{path}: line 2, column a1: ")
        assert value is None or not (math.isfinite(value) and abs(value) <= csv_table.MAX_VALUE)
    else:
        assert value is not None and table.column("a1")[0] == value


def test_described_writes_runs_of_numbered_names_as_ranges():
    assert csv_table.described(["t", "q1", "q2", "q3", "tau1", "x", "q5", "q6"]) == "t, q1..q3, tau1, x, q5..q6"


# -- both callers, one set of rules ----------------------------------------------------------

IDENTIFY_HEADER = ["t", "q1", "q2", "tau1", "tau2"]
TRAJECTORY_HEADER = ["t", "qr1", "qr2", "dqr1", "dqr2", "ddqr1", "ddqr2"]


def _good_rows(header) -> list:
    """30 rows, t every 10 ms, the other columns small numbers."""
    return [[repr(0.01 * k)] + [repr(0.1 * (k + j)) for j in range(1, len(header))] for k in range(30)]


def _identify(path) -> list:
    t, columns = identification.read_csv(path, 2)
    return [t, columns["q"], columns["tau"]]


def _trajectory(path) -> list:
    samples = reference_csv.read(str(path), 2)
    return [samples.t, samples.qr, samples.dqr, samples.ddqr]


READERS = [pytest.param(_identify, IDENTIFY_HEADER, id="identify"),
           pytest.param(_trajectory, TRAJECTORY_HEADER, id="trajectory")]


def _duplicate_second_column(header, rows):
    return [header + [header[1]]] + [row + ["0"] for row in rows]


def _at_line_3_column_2(text):
    def edit(header, rows):
        rows[1][1] = text
        return [header] + rows
    return edit


def _hash_line_3(header, rows):
    rows[1][0] = "#" + rows[1][0]
    return [header] + rows


def _extra_field_line_3(header, rows):
    rows[1].append("1")
    return [header] + rows


#: (edit of (header, rows), the message after "FILE: "; {column} is the second column's name,
#: {fields} the header's number of fields)
SHARED = [
    (_duplicate_second_column, "line 1, column {fields_and_one}: column '{column}' appears twice (also column 2)"),
    (_at_line_3_column_2("1_000"), "line 3, column {column}: not a number: '1_000'"),
    (_at_line_3_column_2("\u0663"), "line 3, column {column}: not a number: '\u0663'"),
    (_at_line_3_column_2("0x1p3"), "line 3, column {column}: not a number: '0x1p3'"),
    (_hash_line_3, "line 3, column t: not a number: '#0.01'"),
    (_extra_field_line_3, "line 3: has {fields_and_one} fields, the header {fields}"),
]


@pytest.mark.parametrize("reader, header", READERS)
@pytest.mark.parametrize("edit, message", SHARED)
def test_both_readers_refuse_the_same_files_with_the_same_line(tmp_path, reader, header, edit, message):
    path = tmp_path / "in.csv"
    path.write_text("".join(",".join(row) + "\n" for row in edit(list(header), _good_rows(header))))
    with pytest.raises(SpecError) as raised:
        reader(path)
    expected = message.format(column=header[1], fields=len(header), fields_and_one=len(header) + 1)
    assert str(raised.value) == f"{path}: {expected}"


@pytest.mark.parametrize("reader, header", READERS)
def test_both_readers_take_a_byte_order_mark_and_crlf(tmp_path, reader, header):
    """identify refused a spreadsheet's BOM as "no column 't'"; the trajectory reader took it."""
    text = "".join(",".join(row) + "\n" for row in [header] + _good_rows(header))
    plain, excel = tmp_path / "plain.csv", tmp_path / "excel.csv"
    plain.write_text(text)
    excel.write_bytes(b"\xef\xbb\xbf" + text.replace("\n", "\r\n").encode())
    for a, b in zip(reader(plain), reader(excel), strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("reader, header", READERS)
def test_both_readers_refuse_text_that_is_not_utf8(tmp_path, reader, header):
    path = tmp_path / "in.csv"
    path.write_bytes((",".join(header) + "\n").encode() + b"0,\xe9" + b",0" * (len(header) - 2) + b"\n")
    with pytest.raises(SpecError, match=r"in.csv: line 2: not UTF-8 text \(byte 0xe9\)$"):
        reader(path)
