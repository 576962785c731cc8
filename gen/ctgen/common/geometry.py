"""Common, geometry: homogeneous transforms and rotations in sympy, shared by the URDF
reader (spec stage) and the chain model (dynamics stage).

Every function returns exact sympy matrices, angles in rad, lengths in m; except
:func:`split_axis_rotation`, which factors a numeric rotation in double precision (to
rounding, AXIS_SPLIT_TOLERANCE) and returns its angle as a float.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import sympy as sp


def translation(x, y, z) -> sp.Matrix:
    return sp.Matrix([[1, 0, 0, x], [0, 1, 0, y], [0, 0, 1, z], [0, 0, 0, 1]])


def homogeneous(rotation: sp.Matrix) -> sp.Matrix:
    out = sp.eye(4)
    out[:3, :3] = rotation
    return out


def rotation_x(angle) -> sp.Matrix:
    c, s = sp.cos(angle), sp.sin(angle)
    return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])


def rotation_y(angle) -> sp.Matrix:
    c, s = sp.cos(angle), sp.sin(angle)
    return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rotation_z(angle) -> sp.Matrix:
    c, s = sp.cos(angle), sp.sin(angle)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rotation_rpy(roll, pitch, yaw) -> sp.Matrix:
    """URDF's fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return rotation_z(yaw) * rotation_y(pitch) * rotation_x(roll)


def rotation_about(axis: sp.Matrix, angle) -> sp.Matrix:
    """Rotation by ``angle`` about the unit ``axis`` (Rodrigues' formula)."""
    if list(axis) == [0, 0, 1]:
        return rotation_z(angle)  # the common case, kept in its tidy textbook form
    if list(axis) == [0, 1, 0]:
        return rotation_y(angle)
    if list(axis) == [1, 0, 0]:
        return rotation_x(angle)
    k = sp.Matrix([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return sp.eye(3) + sp.sin(angle) * k + (1 - sp.cos(angle)) * k * k


def unit(vector) -> sp.Matrix:
    v = sp.Matrix(vector)
    norm = sp.sqrt(sum(e**2 for e in v))
    return v if norm == 1 else v / norm


#: Largest entry-wise difference (the entries are at most 1 in size) at which a constant
#: rotation counts as equal to a signed permutation times a rotation about a joint's axis:
#: four ulps of 1, the rounding of evaluating the rotation's own cosines and sines, so
#: that taking one for the other changes the model by rounding only.
AXIS_SPLIT_TOLERANCE = 4 * 2.0**-52


def _proper_signed_permutations() -> list[np.ndarray]:
    """The 24 rotations whose entries are 0, 1 and -1, in a fixed order."""
    out = []
    for order in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            matrix = np.zeros((3, 3))
            for row, column in enumerate(order):
                matrix[row, column] = signs[row]
            if np.linalg.det(matrix) > 0:
                out.append(matrix)
    return out


def split_axis_rotation(rotation, axis) -> tuple[sp.Matrix, float] | None:
    """Factor a constant rotation F = P Rot(axis, theta) with P a signed permutation.

    A joint whose fixed rotation is such a product turns as Rot(axis, q) after it, so
    F Rot(axis, q) = P Rot(axis, q + theta) exactly: the rotation's cosines and sines move
    into the joint angle's and P only moves and negates entries. URDFs give such
    rotations with the angle rounded (the UR5's pitch 1.57079632679 about its own joint's
    axis, pi/2 - 4.9e-12), where F itself is dense.

    Parameters
    ----------
    rotation : sympy.Matrix, shape (3, 3)
        Numeric (None is returned for a symbolic one).
    axis : sympy.Matrix, shape (3, 1)
        Unit axis, in the coordinates of the frame after F.

    Returns
    -------
    (P, theta) or None
        P as an exact sympy matrix of 0, 1 and -1; theta in rad, the smallest in size of
        the factorisations within AXIS_SPLIT_TOLERANCE. None when F is itself a signed
        permutation, or symbolic, or no factorisation exists.
    """
    entries = list(rotation) + list(axis)
    if not all(sp.sympify(e).is_number for e in entries):
        return None
    f = np.array(rotation.evalf(), dtype=float).reshape(3, 3)
    a = np.array(axis.evalf(), dtype=float).reshape(3)
    if all(value in (0.0, 1.0, -1.0) for value in f.flat):
        return None
    best = None
    for permutation in _proper_signed_permutations():
        turn = permutation.T @ f  # a rotation about the axis, if the factorisation exists
        sine = a @ np.array([turn[2, 1] - turn[1, 2], turn[0, 2] - turn[2, 0], turn[1, 0] - turn[0, 1]]) / 2
        theta = math.atan2(sine, (np.trace(turn) - 1) / 2)
        about = np.array(rotation_about(axis, theta).evalf(), dtype=float).reshape(3, 3)
        if np.max(np.abs(permutation @ about - f)) <= AXIS_SPLIT_TOLERANCE:
            if best is None or abs(theta) < abs(best[1]):
                best = (permutation, theta)
    if best is None:
        return None
    return sp.Matrix(best[0].astype(int)), best[1]
