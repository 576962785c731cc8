"""The certificate along a reference trajectory (ctgen.robustness.certificate): the reference between
samples against scipy's quintic Hermite, the certified interval inside the searched one on the Puma
560, the UR5 and (slow) the Panda, the frozen-time eigenvalues stable at points between samples for
values inside it, and the command's options and output."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import PANDA, UR5, assert_input_error, robot_data
from scipy.interpolate import BPoly

from ctgen import commands, spec
from ctgen.robustness import certificate, gerschgorin, sweep
from ctgen.simulate import reference_csv
from ctgen.spec import uncertain

KP, KV = 100.0, 20.0
#: A second of a sine at 21 samples: small enough for seconds of certificate, slow enough that the
#: arms' searched intervals end inside their payload range.
DURATION, SAMPLES, AMPLITUDE, OMEGA = 1.0, 21, 0.5, 2.0
#: Boxes per ray: the certificate of the tests in a few seconds per arm (the command's default is larger).
BUDGET = 6000
#: Points between samples (never at one) at which the eigenvalues are checked, and values per point.
BETWEEN, VALUES = 200, 3
#: Relative rounding of scipy's evaluation of the interpolant (a few hundred ulps).
SCIPY_ROUNDING = 1e-13
#: The frozen-time test's threshold, as the search's (region.EXACT_MARGIN, LAPACK rounding).
EXACT_MARGIN = 1e-9


def _write_sine(path, n: int, centre) -> str:
    """A sine per joint about ``centre`` (rad), phases 0.7 apart, as a CSV written by hand."""
    t = np.linspace(0.0, DURATION, SAMPLES)[:, None]
    phase = 0.7 * np.arange(n)
    q = np.asarray(centre) + AMPLITUDE * np.sin(OMEGA * t + phase)
    dq = AMPLITUDE * OMEGA * np.cos(OMEGA * t + phase)
    ddq = -AMPLITUDE * OMEGA ** 2 * np.sin(OMEGA * t + phase)
    header = ["t"] + [f"{g}{i + 1}" for g in ("qr", "dqr", "ddqr") for i in range(n)]
    rows = np.column_stack([t, q, dq, ddq])
    path.write_text(",".join(header) + "\n" + "".join(",".join(repr(float(v)) for v in row) + "\n" for row in rows))
    return str(path)


def _scipy_reference(samples) -> list:
    """The quintic Hermite through (q, dq, ddq) at each sample, joint by joint (scipy's BPoly)."""
    return [BPoly.from_derivatives(samples.t, np.stack([samples.qr[:, i], samples.dqr[:, i], samples.ddqr[:, i]],
                                                       axis=1)) for i in range(samples.nq)]


def _study(arm, tmp_path, centre):
    csv = _write_sine(tmp_path / "reference.csv", arm.nq, centre)
    samples = reference_csv.read(csv, arm.nq)
    done = certificate.study(arm, [uncertain.parse_option("payload.mass=0:20")], np.full(arm.nq, KP),
                             np.full(arm.nq, KV), samples, csv, budget=BUDGET)
    return done, samples


def _check(done, samples):
    """Certified inside searched; stable between samples for values inside the certified interval;
    unstable at the searched end's worst point (so the certificate could not reach further)."""
    result, model = done.result, done.model
    entry = result["certificate"]["uncertain"]["payload.mass"]
    (s_low, s_high), (c_low, c_high) = entry["searched"], entry["certified"]
    assert s_low <= c_low <= 0.0 <= c_high <= s_high
    assert c_high > 0.1 * s_high  # a certificate of use, not the nominal alone
    assert entry["searched"] == result["uncertain"]["payload.mass"]["exact"]["interval"]
    evaluator = sweep.load(sweep.analysis_library(model.spec))
    rng = np.random.default_rng(11)
    k = rng.integers(0, len(samples.t) - 1, BETWEEN)
    t = samples.t[k] + rng.uniform(0.02, 0.98, BETWEEN) * np.diff(samples.t)[k]  # strictly between samples
    polynomials = _scipy_reference(samples)
    x = [np.column_stack([p.derivative(d)(t) if d else p(t) for p in polynomials]) for d in range(3)]
    masses = np.concatenate([[c_high], rng.uniform(0, c_high, VALUES - 1)])
    worst = -np.inf
    for mass in masses:
        p = model.plant_parameters(np.full((BETWEEN, 1), mass))
        A1, A2 = evaluator(x[0], x[1], x[2], p, np.full(samples.nq, KP), np.full(samples.nq, KV), model.nominal_p)
        worst = max(worst, np.linalg.eigvals(gerschgorin.interleave(A1, A2)).real.max())
    assert worst < 0, worst
    exact = result["uncertain"]["payload.mass"]["exact"]
    if not exact["holds_to_range_end"][1]:
        point = exact["worst_point"]
        A1, A2 = evaluator(*(np.array([point[key]]) for key in ("q", "dq", "ddqr")),
                           model.plant_parameters(np.array([[s_high]])), np.full(samples.nq, KP),
                           np.full(samples.nq, KV), model.nominal_p)
        assert np.linalg.eigvals(gerschgorin.interleave(A1, A2)).real.max() >= -EXACT_MARGIN
    return c_high, s_high


def test_the_reference_enclosure_holds_scipys_quintic_hermite(tmp_path):
    rng = np.random.default_rng(7)
    csv = _write_sine(tmp_path / "r.csv", 3, [0.1, -0.2, 0.3])
    samples = reference_csv.read(csv, 3)
    polynomials = _scipy_reference(samples)
    count = 60
    k = rng.integers(0, len(samples.t) - 1, count)
    ua = rng.uniform(0, 0.9, count)
    ub = np.minimum(ua + rng.uniform(0, 0.5, count), 1.0)
    lower, upper = certificate.reference_enclosure(samples, k, ua, ub)
    for b in range(count):
        T = samples.t[k[b] + 1] - samples.t[k[b]]
        # inside [t_k, t_k+1): at t_k+1 scipy takes the next interval's polynomial, whose jerk differs
        t = np.minimum(samples.t[k[b]] + np.linspace(ua[b], ub[b], 50) * T, np.nextafter(samples.t[k[b] + 1], 0))
        for m in range(certificate.ORDERS):
            values = np.column_stack([p.derivative(m)(t) if m else p(t) for p in polynomials])
            # scipy's own evaluation rounds, a derivative of order m by about eps |q| m! / T^m
            # (cancellation: the exact fifth derivative lies inside the enclosure, scipy's 1e-7 off)
            slack = SCIPY_ROUNDING * (1 + np.abs(samples.qr).max()) * math.factorial(m) / T ** m + 1e-9 * np.abs(values)
            assert np.all(values >= lower[b, m] - slack) and np.all(values <= upper[b, m] + slack), (b, m)
    # and the floating-point interpolant is the same polynomial (runtime_c's formula)
    t = rng.uniform(samples.t[0], samples.t[-1], 100)
    expected = np.concatenate([np.column_stack([p.derivative(d)(t) if d else p(t) for p in polynomials])
                               for d in range(3)], axis=1)
    np.testing.assert_allclose(certificate.interpolate(samples, t), expected, rtol=1e-9, atol=1e-9)


def test_puma560_certified_inside_searched_and_stable_between_samples(tmp_path):
    done, samples = _study(spec.load("puma560"), tmp_path, [0.2, 0.0, 0.5, -0.5, 0.0, 0.5])
    _check(done, samples)


def test_ur5_certified_inside_searched_and_stable_between_samples(tmp_path):
    done, samples = _study(spec.load(robot_data(UR5)), tmp_path, [0.0, -1.2, 1.2, 0.0, 1.5, 0.0])
    _check(done, samples)


@pytest.mark.slow
def test_panda_certified_inside_searched_and_stable_between_samples(tmp_path):
    arm = spec.load(robot_data(PANDA), selection=spec.ChainSelection(tip="panda_hand"))
    done, samples = _study(arm, tmp_path, [0.0, 0.0, 0.0, -1.6, 0.0, 1.6, 0.0])
    _check(done, samples)


def test_the_command_prints_and_writes_both_intervals(tmp_path, capsys):
    csv = _write_sine(tmp_path / "r.csv", 6, [0.2, 0.0, 0.5, -0.5, 0.0, 0.5])
    out = tmp_path / "out.json"
    argv = ["robustness", "puma560", "--trajectory", "csv", "--trajectory-file", csv, "--uncertain",
            "payload.mass=0:1", "--certificate-boxes", "3000", "--json", str(out)]
    assert commands.main(argv) == 0
    text = capsys.readouterr().out
    data = json.loads(out.read_text())
    entry = data["certificate"]["uncertain"]["payload.mass"]
    (s_low, s_high), (c_low, c_high) = entry["searched"], entry["certified"]
    assert s_low <= c_low <= 0 <= c_high <= s_high <= 1
    assert set(entry["sides"]) == {"+"} and entry["sides"]["+"]["boxes"]["examined"] <= 3000
    assert "frozen-time" in data["certificate"]["covers"] and "time-varying" in data["certificate"]["does_not_cover"]
    assert data["trajectory"]["samples"] == SAMPLES and data["trajectory"]["t"] == [0.0, DURATION]
    assert "certified" in text and "not covered: the stability of the time-varying linear loop" in text
    assert f"trajectory: {csv}, {SAMPLES} samples" in text


@pytest.mark.parametrize("extra, message", [
    (["--analysis", "egeland"], "--trajectory, --trajectory-file and --certificate-boxes belong to the region"),
    (["--region", "q1=0:1"], "describe the Sobol region"),
    (["--monte-carlo", "2"], "describe the Sobol region"),
])
def test_options_that_do_not_go_with_a_trajectory_are_one_line(tmp_path, capsys, extra, message):
    csv = _write_sine(tmp_path / "r.csv", 6, np.zeros(6))
    out = tmp_path / "out.json"
    assert_input_error(["robustness", "puma560", "--trajectory", "csv", "--trajectory-file", csv, *extra,
                        "--json", str(out)], capsys, message, out)


def test_the_trajectory_and_its_file_go_together(tmp_path, capsys):
    out = tmp_path / "out.json"
    assert_input_error(["robustness", "puma560", "--trajectory", "csv", "--json", str(out)], capsys,
                       "--trajectory csv and --trajectory-file F go together", out)
    assert_input_error(["robustness", "puma560", "--certificate-boxes", "10", "--json", str(out)], capsys,
                       "--certificate-boxes belongs to --trajectory csv", out)


def test_a_bad_reference_file_is_one_line_naming_file_line_and_column(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    header = ",".join(["t"] + [f"{g}{i + 1}" for g in ("qr", "dqr", "ddqr") for i in range(6)])
    bad.write_text(header + "\n" + ",".join(["0"] * 19) + "\n" + ",".join(["0.1", "nan"] + ["0"] * 17) + "\n")
    out = tmp_path / "out.json"
    assert_input_error(["robustness", "puma560", "--trajectory", "csv", "--trajectory-file", str(bad),
                        "--json", str(out)], capsys, f"{bad}: line 3, column qr1: must be a finite number", out)
