"""The sine a joint-space run follows on an arm with limits when told none
(ctgen.simulate.reference_fit): inside the ranges, within the effort limits, and the book's
own reference untouched on planar2."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import PANDA, robot_data

from ctgen import spec
from ctgen.commands import main
from ctgen.simulate import reference_fit


def _joint(lower=None, upper=None, effort=None) -> SimpleNamespace:
    """What reference_fit reads of a JointSpec: its type, range and effort limit."""
    return SimpleNamespace(type="revolute", lower=lower, upper=upper, effort=effort)


def test_the_sine_sits_in_the_middle_of_each_range_and_fits_a_narrow_one():
    joints = [_joint(-3.07, -0.07), _joint(), _joint(0.0, 0.1)]
    fitted = reference_fit.fit(joints, 0.1, None)
    assert fitted.offset == [-1.57, 0.0, 0.05]
    assert fitted.amplitude == [0.1, 0.1, round(0.95 * 0.05, reference_fit.DECIMALS)]
    for joint, offset, amplitude in zip(joints, fitted.offset, fitted.amplitude):
        if joint.lower is not None:
            assert joint.lower < offset - amplitude and offset + amplitude < joint.upper


def test_the_offset_moves_until_a_gravity_torque_fits_its_effort_limit():
    """A shoulder whose gravity torque is 60 cos(q) N m against a 50 N m limit, its range
    [-1, 2] rad: at the middle, 0.5 rad, the torque is 52.7 N m; the search moves it where
    60 |cos(q + 0.1 sin)| stays within EFFORT_FRACTION of 50 N m, and the second joint, whose
    offset changes nothing, stays at its middle."""
    joints = [_joint(-1.0, 2.0, effort=50.0), _joint(-1.0, 1.0, effort=10.0)]
    shape = 0.1 * np.sin(np.linspace(0, 2 * np.pi, 50))

    def torque(offset):
        return np.column_stack([60 * np.cos(offset[0] + shape), 0 * shape])

    assert reference_fit.worst_effort_ratio(torque, reference_fit.range_middle(joints), np.array([50.0, 10.0])) > 1
    fitted = reference_fit.fit(joints, 0.1, torque)
    q = fitted.offset[0] + shape
    assert np.max(60 * np.abs(np.cos(q))) <= reference_fit.EFFORT_FRACTION * 50
    assert -1.0 < q.min() and q.max() < 2.0
    assert fitted.offset[1] == pytest.approx(0.0, abs=1e-3)
    assert fitted.offset[0] > math.acos(reference_fit.EFFORT_FRACTION * 50 / 60) - 0.1 - 1e-9


def test_builtins_without_limits_keep_the_book_reference():
    for name in ("planar2", "puma560", "stanford"):
        assert not reference_fit.has_limits(spec.load(name).joints)


def test_a_default_panda_run_stays_inside_its_ranges_and_says_where_it_runs(capsys, tmp_path):
    """The Panda's fourth joint lives in [-3.07, -0.07] rad: the book's sine about 0 left it
    in 3728 of 5001 rows. The default run now prints no warning, names its posture, and its
    reference stays inside every range."""
    log = tmp_path / "panda.csv"
    assert main(["simulate", robot_data(PANDA), "--tip", "panda_hand", "--duration", "2", "--csv", str(log)]) == 0
    out, err = capsys.readouterr()
    assert "warning" not in err
    assert "reference about the arm's limits: --offset 0.0,0.0,0.0,-1.5708,0.0,1.8675,0.0" in out
    assert "reference outside a joint's range in 0 rows, torque above an effort limit in 0 rows" in out
    data = np.genfromtxt(log, delimiter=",", names=True)
    arm = spec.load(robot_data(PANDA), selection=spec.ChainSelection(tip="panda_hand"))
    for i, joint in enumerate(arm.joints):
        assert joint.lower < data[f"qr{i + 1}"].min() and data[f"qr{i + 1}"].max() < joint.upper
