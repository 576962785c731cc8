"""``ctgen validate``: passes on correct code and fails on code generated from another arm."""

from __future__ import annotations

import pytest

from ctgen import spec
from ctgen.analysis import validate
from ctgen.codegen import pipeline
from ctgen.common.verification import central_difference


def test_planar2_validates(planar2_spec, planar2_dir):
    report = validate.validate(planar2_spec, samples=100, generated_dir=planar2_dir)
    assert report.passed, report.table()
    quantities = {c.quantity for c in report.checks}
    assert quantities == set(validate.QUANTITIES + validate.KINEMATICS)


@pytest.mark.slow
def test_builtin_dh_arms_validate():
    for name in ("puma560", "stanford"):
        report = validate.validate(spec.load(name), samples=50)
        assert report.passed, report.table()


def test_validation_catches_a_wrong_model(tmp_path, planar2_spec):
    """C generated for m2 = 1.1 kg, checked against the references for m2 = 1 kg, must fail."""
    heavier = spec.parse(
        spec.builtin_text("planar2").replace(b"m2 = 1.0 ", b"m2 = 1.1 "), "heavier.toml")
    assert dict(heavier.parameters)["m2"] == 1.1
    pipeline.generate(heavier).write(tmp_path)
    report = validate.validate(planar2_spec, samples=5, generated_dir=tmp_path)
    assert not report.passed
    failed = {c.quantity for c in report.checks if not c.passed}
    assert {"M", "N", "G", "id", "ct_pd"} <= failed
    assert "SOME CHECKS FAILED" in report.table()


def test_central_difference_of_a_closed_form():
    import numpy as np

    f = lambda x: np.array([np.sin(x[0]) * x[1], x[1] ** 3])  # noqa: E731
    x = np.array([0.4, 1.3])
    J = central_difference(f, x)
    exact = np.array([[np.cos(0.4) * 1.3, np.sin(0.4)], [0.0, 3 * 1.3**2]])
    assert np.max(np.abs(J - exact)) < 1e-9
