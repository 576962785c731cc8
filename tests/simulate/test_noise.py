"""Measurement noise (runtime_c/noise.c) through ctgen simulate: seeded, Gaussian with the
standard deviations asked for, on the log only unless --noisy-feedback."""

from __future__ import annotations

import numpy as np
import pytest
import reference_planar2 as book
from conftest import assert_input_error
from scipy import stats

from ctgen.simulate.closed_loop import run
from ctgen.simulate.options import from_fields

STD_Q, STD_DQ, STD_TAU = 1e-3, 2e-2, 0.5
#: Sample mean and standard deviation of N normal draws: the mean's standard error is
#: std / sqrt(N), the standard deviation's about std / sqrt(2 N); 5 of them leave a seeded
#: run's figures a margin that a wrong scale (a factor sqrt(2), a uniform) cannot hide in.
STANDARD_ERRORS = 5.0
#: A Kolmogorov-Smirnov p-value below this would say the noise is not Gaussian.
KS_LEVEL = 1e-3
#: The controller recomputed in Python from the logged (noisy) state: ct_pd in double
#: precision against the C law, a few hundred flops apart.
SAME_LAW = 1e-10


def _run(planar2_dir, fields: dict | None = None):
    return run(planar2_dir, "planar2", 2, from_fields(fields or {}))


@pytest.fixture(scope="module")
def runs(planar2_dir):
    """The nominal run and the same run with noise on every channel (default 5 s)."""
    noisy = {"noise.q": [STD_Q], "noise.dq": [STD_DQ], "noise.tau": [STD_TAU], "noise.seed": 7}
    return _run(planar2_dir), _run(planar2_dir, noisy)


def test_noise_is_on_the_log_only(runs):
    """The loop is the nominal one: the reference and the true tracking error e agree to
    the bit, and what the log adds to q, dq, tau is the noise."""
    nominal, noisy = runs
    np.testing.assert_array_equal(noisy.block("e"), nominal.block("e"))
    np.testing.assert_array_equal(noisy.block("qr"), nominal.block("qr"))
    assert not np.array_equal(noisy.block("q"), nominal.block("q"))


@pytest.mark.parametrize("block, std", [("q", STD_Q), ("dq", STD_DQ), ("tau", STD_TAU)])
def test_logged_noise_has_the_asked_for_statistics(runs, block, std):
    nominal, noisy = runs
    noise = (noisy.block(block) - nominal.block(block)).ravel()
    n = noise.size
    assert abs(noise.mean()) < STANDARD_ERRORS * std / np.sqrt(n)
    assert abs(noise.std() - std) < STANDARD_ERRORS * std / np.sqrt(2 * n)
    assert stats.kstest(noise / std, "norm").pvalue > KS_LEVEL
    # independent between joints and between samples
    a, b = (noisy.block(block) - nominal.block(block)).T
    assert abs(np.corrcoef(a, b)[0, 1]) < STANDARD_ERRORS / np.sqrt(n / 2)
    assert abs(np.corrcoef(a[1:], a[:-1])[0, 1]) < STANDARD_ERRORS / np.sqrt(n / 2)


def test_the_seed_reproduces_and_changes_the_noise(planar2_dir, runs):
    _, noisy = runs
    again = _run(planar2_dir, {"noise.q": [STD_Q], "noise.dq": [STD_DQ], "noise.tau": [STD_TAU], "noise.seed": 7})
    assert again.csv_text == noisy.csv_text
    other = _run(planar2_dir, {"noise.q": [STD_Q], "noise.dq": [STD_DQ], "noise.tau": [STD_TAU], "noise.seed": 8})
    assert not np.array_equal(other.block("q"), noisy.block("q"))
    # one channel's noise does not depend on whether another is on
    q_only = _run(planar2_dir, {"noise.q": [STD_Q], "noise.seed": 7})
    np.testing.assert_array_equal(q_only.block("q"), noisy.block("q"))
    np.testing.assert_array_equal(q_only.block("tau"), runs[0].block("tau"))


def test_noisy_feedback_feeds_the_logged_measurement_to_the_law(planar2_dir, planar2_lib):
    """--noisy-feedback: the logged torque is ct_pd evaluated at the logged (noisy) q and
    dq, and the loop now differs from the nominal one; zero noise changes nothing."""
    kw = {"timing.mode": "continuous", "timing.duration": 1.0}
    nominal = _run(planar2_dir, kw)
    silent = _run(planar2_dir, {"noise.feedback": True, **kw})
    np.testing.assert_array_equal(silent.data, nominal.data)
    fed = _run(planar2_dir, {"noise.q": [STD_Q], "noise.dq": [STD_DQ], "noise.feedback": True, **kw})
    assert np.abs(fed.block("e") - nominal.block("e")).max() > STD_Q / 10
    kp, kv = np.full(2, 100.0), np.full(2, 20.0)
    worst = 0.0
    for row in range(0, len(fed.t), 97):
        qr, dqr, ddqr = book.sine_reference(fed.t[row])
        q, dq = fed.block("q")[row], fed.block("dq")[row]
        tau = planar2_lib["ct_pd"](q, dq, qr, dqr, ddqr, kp, kv)[0]
        worst = max(worst, float(np.abs(tau - fed.block("tau")[row]).max() / np.abs(tau).max()))
    assert worst < SAME_LAW


@pytest.mark.parametrize("argv, message", [
    (["--noise-q", "-0.1"], "--noise-q: every value must be >= 0"),
    (["--noise-tau", "1,2,3"], "--noise-tau: expected 1 or 2 values"),
    (["--seed", "-3"], "--seed: must be an integer in [0, 2^64)"),
])
def test_bad_noise_options_are_one_line_exit_2(tmp_path, capsys, argv, message):
    csv = tmp_path / "run.csv"
    assert_input_error(["simulate", "planar2", "--csv", str(csv), *argv], capsys, message, csv)
