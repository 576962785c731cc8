"""Reference trajectories from CSV samples (ctgen.simulate.reference_csv, runtime_c/trajectory.c):
the built-in sine again from its samples, holding after the end, and every bad file."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import reference_planar2 as book
from conftest import assert_input_error

from ctgen import commands
from ctgen.common.errors import SpecError
from ctgen.simulate import reference_csv
from ctgen.simulate.closed_loop import run
from ctgen.simulate.options import from_fields

AMPLITUDE, PERIOD = 0.1, 2.0
OMEGA = 2 * math.pi / PERIOD


def _sine_csv(path, dt, t_end=5.0, columns=None):
    """The built-in sine (Example 3.4-1: joint i phase (i-1) pi/2) sampled every dt."""
    t = np.arange(0.0, t_end + dt / 2, dt)
    refs = [book.sine_reference(tk, AMPLITUDE, PERIOD) for tk in t]
    qr, dqr, ddqr = (np.array([r[j] for r in refs]) for j in range(3))
    table = {"t": t, "qr1": qr[:, 0], "qr2": qr[:, 1], "dqr1": dqr[:, 0], "dqr2": dqr[:, 1],
             "ddqr1": ddqr[:, 0], "ddqr2": ddqr[:, 1]}
    names = columns or list(table)
    lines = [",".join(names)] + [",".join(repr(float(table[n][k])) if n in table else "0" for n in names)
                                 for k in range(len(t))]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def hermite_error_bound(dt: float, derivative: int) -> float:
    """A proven bound on the error e = f - p of quintic Hermite interpolation of the sine
    over a sample interval dt, with M = max|f^(6)| = A w^6 (e^(6) = f^(6)): e has triple
    zeros at both ends, so |e| <= M/6! (dt/2)^6; by Rolle e' has 5 zeros in the interval and
    e'' 4, so |e^(d)| <= M dt^(6-d) / (6-d)! (the interpolation error through those zeros)."""
    scale = AMPLITUDE * OMEGA**6
    if derivative == 0:
        return scale * (dt / 2) ** 6 / math.factorial(6)
    return scale * dt ** (6 - derivative) / math.factorial(6 - derivative)


def _run(planar2_dir, fields: dict | None = None):
    return run(planar2_dir, "planar2", 2, from_fields(fields or {}))


@pytest.mark.parametrize("timing", ["book", "continuous"])
def test_the_sine_from_its_samples_is_the_built_in_sine(planar2_dir, tmp_path, timing):
    """Sampled every 10 ms and interpolated, the sine gives the built-in run to the
    interpolation error: the reference (logged qr) within the bound on qr, the arm within
    that plus the bound on kp qr + kv dqr + ddqr over kp (the static gain of the critically
    damped error dynamics, whose impulse response is positive)."""
    dt = 0.01
    built_in = _run(planar2_dir, {"timing.mode": timing})
    sampled = _run(planar2_dir, {"timing.mode": timing, "reference.kind": "csv", "reference.file": _sine_csv(tmp_path / "s.csv", dt)})
    bound_q = hermite_error_bound(dt, 0)
    forcing = 100 * bound_q + 20 * hermite_error_bound(dt, 1) + hermite_error_bound(dt, 2)
    rounding = 1e-13  # the two runs' own rounding over 5000 steps, as SAME_SCHEME in test_simulate
    assert np.abs(sampled.block("qr") - built_in.block("qr")).max() < bound_q + rounding
    assert np.abs(sampled.block("q") - built_in.block("q")).max() < bound_q + forcing / 100 + rounding
    assert np.abs(sampled.block("e") - built_in.block("e")).max() < bound_q + forcing / 100 + rounding


def test_interpolation_error_falls_as_the_sixth_power_of_the_sample_interval(planar2_dir, tmp_path):
    """Quintic Hermite: halving the interval divides the reference's error by 2^6 = 64."""
    built_in = _run(planar2_dir, {"timing.mode": "continuous"})
    errors = []
    for dt in (0.2, 0.1):
        sampled = _run(planar2_dir, {"timing.mode": "continuous", "reference.kind": "csv", "reference.file": _sine_csv(tmp_path / f"s{dt}.csv", dt)})
        errors.append(np.abs(sampled.block("qr") - built_in.block("qr")).max())
    assert 40 < errors[0] / errors[1] < 100
    assert errors[0] < hermite_error_bound(0.2, 0)


def test_the_reference_is_held_after_the_last_sample(planar2_dir, tmp_path):
    path = _sine_csv(tmp_path / "short.csv", 0.01, t_end=1.0)
    result = _run(planar2_dir, {"reference.kind": "csv", "reference.file": path, "timing.duration": 3.0})
    after = result.t > 1.0
    last = reference_csv.read(path, 2).qr[-1]
    np.testing.assert_array_equal(result.block("qr")[after], np.tile(last, (after.sum(), 1)))
    assert np.abs(result.block("dq")[-1]).max() < 1e-6  # at rest on the held target


def test_column_order_and_other_columns_do_not_matter(planar2_dir, tmp_path):
    plain = _run(planar2_dir, {"reference.kind": "csv", "reference.file": _sine_csv(tmp_path / "a.csv", 0.05), "timing.duration": 1.0})
    shuffled = _sine_csv(tmp_path / "b.csv", 0.05, columns=["ddqr2", "qr1", "tau1", "t", "dqr2", "qr2", "ddqr1", "dqr1"])
    other = _run(planar2_dir, {"reference.kind": "csv", "reference.file": shuffled, "timing.duration": 1.0})
    assert other.csv_text == plain.csv_text


def test_the_duration_defaults_to_the_last_sample(tmp_path, capsys):
    from ctgen import commands

    path = _sine_csv(tmp_path / "s.csv", 0.01, t_end=2.5)
    assert commands.main(["simulate", "planar2", "--trajectory", "csv", "--trajectory-file", path]) == 0
    assert "0 to 2.5 s, 2501 rows" in capsys.readouterr().out


HEADER = "t,qr1,qr2,dqr1,dqr2,ddqr1,ddqr2\n"


@pytest.mark.parametrize("text, message", [
    ("", "empty file"),
    ("t,qr1,qr2,dqr1,dqr2,ddqr1\n0,0,0,0,0,0\n",
     "line 1: missing column 'ddqr2' (the trajectory needs t, qr1..qr2, dqr1..dqr2, ddqr1..ddqr2)"),
    ("qr1,qr2,dqr1,dqr2,ddqr1,ddqr2\n", "line 1: missing column 't'"),
    (HEADER.strip() + ",qr3\n", "line 1: has columns for joint 3, but the arm has 2 joints"),
    ("t,t,qr1\n", "line 1, column 2: column 't' appears twice"),
    (HEADER + "0,0,0,0,0,0,0\n0.1,0,nan,0,0,0,0\n", "line 3, column qr2: must be a finite number"),
    (HEADER + "0,0,0,0,0,0,0\n0.1,0,zero,0,0,0,0\n", "line 3, column qr2: not a number: 'zero'"),
    # float() reads "1_0" as 10; ctgen_sim's strtod, and any CSV reader, do not
    (HEADER + "0,0,0,0,0,0,0\n0.1,0,1_0,0,0,0,0\n", "line 3, column qr2: not a number: '1_0'"),
    (HEADER + "0,0,0,0,0,0,0\n0.1,0,0,0,0,1e300,0\n", "line 3, column ddqr1: must be a finite number"),
    (HEADER + "0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n", "line 3, column t: t = 0.0 does not increase"),
    (HEADER + "0,0,0,0,0,0,0\n0.1,0,0\n", "line 3: has 3 fields, the header 7"),
    (HEADER + "0,0,0,0,0,0,0\n", "has 1 samples; a trajectory needs at least 2"),
    # a jump of 1e12 rad between samples 2e-17 s apart: torques of 1e54, exit 0, before
    (HEADER + "0,0,0,0,0,0,0\n2e-17,0,1e12,0,0,0,0\n",
     "line 3, column qr2: changes by 1e+12 in 2e-17 s from the previous sample, an acceleration of 2.5e+45"),
    (HEADER + "0,0,0,0,0,0,0\n1e-9,0,0,0,5e3,0,0\n", "line 3, column dqr2: changes by 5000 in 1e-09 s"),
])
def test_bad_trajectory_files_are_one_line_exit_2(tmp_path, capsys, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    csv = tmp_path / "run.csv"
    argv = ["simulate", "planar2", "--trajectory", "csv", "--trajectory-file", str(path), "--csv", str(csv)]
    assert_input_error(argv, capsys, f"{path}: {message}", csv)


def test_unreadable_and_binary_trajectory_files(tmp_path, capsys):
    csv = tmp_path / "run.csv"
    missing = str(tmp_path / "none.csv")
    assert_input_error(["simulate", "planar2", "--trajectory", "csv", "--trajectory-file", missing, "--csv", str(csv)],
                       capsys, "cannot read the trajectory", csv)
    binary = tmp_path / "bin.csv"
    binary.write_bytes(b"t,qr1\xff\n")
    with pytest.raises(SpecError, match="not UTF-8"):
        reference_csv.read(str(binary), 2)


def test_options_that_go_together(tmp_path, capsys):
    csv = tmp_path / "run.csv"
    assert_input_error(["simulate", "planar2", "--trajectory", "csv", "--csv", str(csv)], capsys,
                       "--trajectory-file: needed with --trajectory csv", csv)


def test_a_byte_order_mark_and_crlf_line_ends_are_read(tmp_path):
    """A spreadsheet's "CSV UTF-8" export: BOM, CRLF; the same samples as plain text."""
    rows = HEADER + "0,0.5,0,0,0,0,0\n0.1,0,0,1,0,0,2\n"
    plain, excel = tmp_path / "plain.csv", tmp_path / "excel.csv"
    plain.write_text(rows)
    excel.write_bytes(b"\xef\xbb\xbf" + rows.replace("\n", "\r\n").encode())
    a, b = reference_csv.read(str(plain), 2), reference_csv.read(str(excel), 2)
    for name in ("t", "qr", "dqr", "ddqr"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert b.qr[0, 0] == 0.5 and b.ddqr[1, 1] == 2.0


@pytest.mark.parametrize("special, message", [
    ("/dev/zero", "/dev/zero: cannot read the trajectory: not a regular file or a pipe"),
    ("fifo", "fifo: empty file"),  # a FIFO nobody writes to: read as empty, not waited on
])
def test_devices_and_fifos_are_refused_without_hanging(tmp_path, capsys, monkeypatch, special, message):
    import os

    monkeypatch.chdir(tmp_path)
    if special == "fifo":
        os.mkfifo(special)
    csv = tmp_path / "run.csv"
    argv = ["simulate", "planar2", "--trajectory", "csv", "--trajectory-file", special, "--csv", str(csv)]
    assert_input_error(argv, capsys, message, csv)


def test_an_output_over_the_reference_is_refused(tmp_path, capsys):
    """``simulate --trajectory-file R.csv --csv R.csv`` replaced its reference and exited 0
    (issue 23); now one line, the reference kept byte for byte."""
    reference = Path(_sine_csv(tmp_path / "r.csv", 0.05))
    before = reference.read_bytes()
    for option in ("--csv", "--plot"):
        target = tmp_path / ("r.csv" if option == "--csv" else "r.png")
        if option == "--plot":
            reference = reference.rename(target)
        try:
            status = commands.main(["simulate", "planar2", "--trajectory", "csv", "--trajectory-file", str(reference),
                                    option, str(tmp_path / "." / target.name)])
        except SystemExit as exc:
            status = exc.code
        assert status == 2 and "is the input --trajectory-file" in capsys.readouterr().err
        assert reference.read_bytes() == before
