"""Common, geometry: homogeneous transforms and rotations in sympy, shared by the URDF
reader (spec stage) and the chain model (dynamics stage).

Every function returns exact sympy matrices; angles in rad, lengths in m.
"""

from __future__ import annotations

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
