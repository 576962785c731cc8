"""common.geometry: rotations, and splitting a joint's fixed rotation into a signed
permutation and a turn about the joint's own axis."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from ctgen.common import geometry


def _numbers(matrix) -> np.ndarray:
    return np.array(matrix.evalf(), dtype=float)


def test_the_ur5_pitch_is_a_permutation_and_a_small_turn():
    # UR5: rpy (0, 1.57079632679, 0) before a joint about y: pi/2 exactly, then -4.9e-12 rad
    fixed = geometry.rotation_rpy(0, sp.Float(1.57079632679), 0)
    permutation, theta = geometry.split_axis_rotation(fixed, sp.Matrix([0, 1, 0]))
    assert permutation == sp.Matrix([[0, 0, 1], [0, 1, 0], [-1, 0, 0]])
    assert theta == pytest.approx(1.57079632679 - np.pi / 2, abs=1e-16)
    rebuilt = _numbers(permutation) @ _numbers(geometry.rotation_y(theta))
    assert np.abs(rebuilt - _numbers(fixed)).max() <= geometry.AXIS_SPLIT_TOLERANCE


@pytest.mark.parametrize("axis", [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, -1]])
def test_any_permutation_times_a_turn_is_split_back(axis):
    rng = np.random.default_rng(5)
    permutations = geometry._proper_signed_permutations()
    assert len(permutations) == 24
    a = sp.Matrix(axis)
    for _ in range(20):
        p = permutations[rng.integers(24)]
        turn = geometry.rotation_about(a, sp.Float(rng.uniform(-0.7, 0.7)))
        fixed = sp.Matrix(p.astype(int)) * turn
        got, theta = geometry.split_axis_rotation(fixed, a)
        assert all(x in (0, 1, -1) for x in got)
        rebuilt = _numbers(got) @ _numbers(geometry.rotation_about(a, theta))
        assert np.abs(rebuilt - _numbers(fixed)).max() <= geometry.AXIS_SPLIT_TOLERANCE
        assert abs(theta) <= np.pi / 4 + 1e-12  # the smallest of the splits


def test_what_cannot_or_need_not_be_split_is_none():
    z = sp.Matrix([0, 0, 1])
    assert geometry.split_axis_rotation(sp.Matrix([[0, -1, 0], [1, 0, 0], [0, 0, 1]]), z) is None  # already
    assert geometry.split_axis_rotation(geometry.rotation_x(sp.Float(0.3)), z) is None  # about another axis
    assert geometry.split_axis_rotation(geometry.rotation_z(sp.Symbol("t")), z) is None  # symbolic
    # a turn about the axis off by more than rounding from a permutation times it
    off = geometry.rotation_z(sp.Float(0.3)) * geometry.rotation_x(sp.Float(1e-9))
    assert geometry.split_axis_rotation(off, z) is None
