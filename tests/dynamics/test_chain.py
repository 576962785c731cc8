"""Dynamics, chain (gen/ctgen/dynamics/chain.py) and common, geometry (gen/ctgen/common/geometry.py):
joint placements, rotations and motions against transforms worked by hand."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from scipy.spatial.transform import Rotation
from specs import JOINT_ROW, PLACED_JOINT, PLANAR2_MDH, PLANAR2_ORIGIN, SLIDER

from ctgen import spec
from ctgen.common import geometry
from ctgen.dynamics import chain

#: Numeric comparisons of matrices evaluated from exact sympy: a handful of flops in
#: double precision, so rounding stays below 1e-14 for O(1) angles and lengths.
ROUNDING = 1e-12

q1, q2, q, a1, a2 = sp.symbols("q1 q2 q a1 a2", real=True)


def _is_zero(matrix: sp.Matrix) -> bool:
    return sp.simplify(matrix) == sp.zeros(*matrix.shape)


def _transform(joint: chain.Joint, value) -> sp.Matrix:
    """T_{i-1,i}(q) = A Motion(axis, q) B, the chain's one form per joint (its docstring)."""
    return joint.before * chain.joint_motion(joint, value) * joint.after


def _planar_chain(text: bytes) -> tuple[chain.Chain, dict]:
    robot = spec.parse(text, "test")
    return chain.chain_from_spec(robot), robot.symbols


def _numeric(expr, values: dict) -> np.ndarray:
    return np.array(sp.Matrix(expr).subs(values).evalf(), dtype=float)


# The planar elbow arm in the three placements a spec may use: the built-in planar2
# (standard DH), specs.PLANAR2_MDH and specs.PLANAR2_ORIGIN. The tip is a2 beyond the
# last joint along its link's x axis (DH: the last frame's origin; MDH and origin:
# frame 2 sits at the elbow, so the tip is frame 2 times Tx(a2)).
PLANAR_DH = spec.builtin_text("planar2")


def _tip_by_hand(s):
    """Textbook forward kinematics of the planar elbow arm (Lewis et al. Example 2.2-2)."""
    return sp.Matrix([s["a1"] * sp.cos(q1) + s["a2"] * sp.cos(q1 + q2),
                      s["a1"] * sp.sin(q1) + s["a2"] * sp.sin(q1 + q2), 0])


@pytest.mark.parametrize("text, tip_offset", [(PLANAR_DH, False), (PLANAR2_MDH, True), (PLANAR2_ORIGIN, True)],
                         ids=["dh", "mdh", "origin"])
def test_planar_arm_tip_position(text, tip_offset):
    arm, s = _planar_chain(text)
    assert arm.nq == 2
    base_to_2 = _transform(arm.joints[0], q1) * _transform(arm.joints[1], q2)
    tip = base_to_2 * (sp.Matrix([s["a2"], 0, 0, 1]) if tip_offset else sp.Matrix([0, 0, 0, 1]))
    assert _is_zero(tip[:3, 0] - _tip_by_hand(s))
    # The tip frame is rotated by q1 + q2 about z in every placement.
    assert _is_zero(base_to_2[:3, :3] - geometry.rotation_z(q1 + q2))


def test_dh_elbow_frame_is_at_the_elbow():
    arm, s = _planar_chain(PLANAR_DH)
    elbow = _transform(arm.joints[0], q1)[:3, 3]
    assert _is_zero(elbow - sp.Matrix([s["a1"] * sp.cos(q1), s["a1"] * sp.sin(q1), 0]))


# General rows (specs.JOINT_ROW), alpha, d and theta offsets all non-zero, against the closed forms.
def test_standard_dh_row_matches_the_textbook_matrix():
    # Spong, Hutchinson and Vidyasagar eq. 3.10: A = Rz(theta) Tz(d) Tx(a) Rx(alpha),
    # with the joint variable added to theta.
    robot = spec.parse(JOINT_ROW.format(placement="dh").encode(), "test")
    s = robot.symbols
    (joint,) = chain.chain_from_spec(robot).joints
    th, al = q + s["theta"], s["alpha"]
    by_hand = sp.Matrix([
        [sp.cos(th), -sp.sin(th) * sp.cos(al), sp.sin(th) * sp.sin(al), s["a"] * sp.cos(th)],
        [sp.sin(th), sp.cos(th) * sp.cos(al), -sp.cos(th) * sp.sin(al), s["a"] * sp.sin(th)],
        [0, sp.sin(al), sp.cos(al), s["d"]],
        [0, 0, 0, 1]])
    assert _is_zero(_transform(joint, q) - by_hand)


def test_modified_dh_row_matches_the_textbook_matrix():
    # Craig eq. 3.6: T = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i).
    robot = spec.parse(JOINT_ROW.format(placement="mdh").encode(), "test")
    s = robot.symbols
    (joint,) = chain.chain_from_spec(robot).joints
    th, al, d = q + s["theta"], s["alpha"], s["d"]
    by_hand = sp.Matrix([
        [sp.cos(th), -sp.sin(th), 0, s["a"]],
        [sp.sin(th) * sp.cos(al), sp.cos(th) * sp.cos(al), -sp.sin(al), -sp.sin(al) * d],
        [sp.sin(th) * sp.sin(al), sp.cos(th) * sp.sin(al), sp.cos(al), sp.cos(al) * d],
        [0, 0, 0, 1]])
    assert _is_zero(_transform(joint, q) - by_hand)


def _rotation_matrix_numpy(axis, angle):
    """Rodrigues in its outer-product form: R = c I + (1 - c) k k^T + s [k]x."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.cos(angle) * np.eye(3) + (1 - np.cos(angle)) * np.outer(k, k) + np.sin(angle) * cross


@pytest.mark.parametrize("axis", [(0, 0, 1), (0, 1, 0), (1, 0, 0), (2, -1, 2), (1, 1, 0)])
def test_rotation_about_matches_rodrigues_and_scipy(axis):
    angle = 0.83
    unit_axis = geometry.unit(axis)
    got = _numeric(geometry.rotation_about(unit_axis, angle), {})
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    np.testing.assert_allclose(got, _rotation_matrix_numpy(axis, angle), atol=ROUNDING)
    np.testing.assert_allclose(got, Rotation.from_rotvec(angle * k).as_matrix(), atol=ROUNDING)
    np.testing.assert_allclose(got @ k, k, atol=ROUNDING)  # the axis is fixed


def test_rotation_about_z_is_rotation_z_symbolically():
    assert geometry.rotation_about(sp.Matrix([0, 0, 1]), q) == geometry.rotation_z(q)
    by_hand = sp.Matrix([[sp.cos(q), -sp.sin(q), 0], [sp.sin(q), sp.cos(q), 0], [0, 0, 1]])
    assert geometry.rotation_z(q) == by_hand
    # A general axis through Rodrigues reduces to the same matrix when the axis is z.
    general = sp.eye(3) + sp.sin(q) * sp.Matrix([[0, -1, 0], [1, 0, 0], [0, 0, 0]]) \
        + (1 - sp.cos(q)) * sp.Matrix([[0, -1, 0], [1, 0, 0], [0, 0, 0]]) ** 2
    assert _is_zero(general - geometry.rotation_z(q))


def test_rotation_rpy_is_urdf_fixed_axis_convention():
    # URDF: rpy are rotations about the fixed x, y, z axes in that order, R = Rz(y) Ry(p) Rx(r).
    roll, pitch, yaw = 0.3, -0.7, 1.9
    cr, sr, cp, sp_, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp_], [0, 1, 0], [-sp_, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    got = _numeric(geometry.rotation_rpy(roll, pitch, yaw), {})
    np.testing.assert_allclose(got, rz @ ry @ rx, atol=ROUNDING)
    # scipy's extrinsic "xyz" Euler angles are the same convention.
    np.testing.assert_allclose(got, Rotation.from_euler("xyz", [roll, pitch, yaw]).as_matrix(), atol=ROUNDING)
    # ... and not the reverse product (the test would catch a swapped order).
    assert np.abs(got - rx @ ry @ rz).max() > 0.1


def test_origin_placement_applies_xyz_then_rpy():
    (joint,) = chain.chain_from_spec(spec.parse(PLACED_JOINT, "test")).joints
    at_zero = _numeric(_transform(joint, 0), {})
    np.testing.assert_allclose(at_zero[:3, 3], [0.1, 0.2, 0.3], atol=ROUNDING)
    np.testing.assert_allclose(at_zero[:3, :3], Rotation.from_euler("xyz", [0.3, -0.7, 1.9]).as_matrix(),
                               atol=ROUNDING)


def test_prismatic_motion_translates_along_the_unit_axis():
    (joint,) = chain.chain_from_spec(spec.parse(SLIDER, "test")).joints
    assert joint.kind == "prismatic"
    motion = chain.joint_motion(joint, q)
    # |(1, 2, 2)| = 3: the unit axis is (1, 2, 2) / 3, so q metres move (q/3, 2q/3, 2q/3).
    assert motion[:3, :3] == sp.eye(3)
    assert _is_zero(motion[:3, 3] - sp.Matrix([q / 3, 2 * q / 3, 2 * q / 3]))
    assert motion[3, :] == sp.Matrix([[0, 0, 0, 1]])


def test_prismatic_dh_joint_moves_along_z():
    robot = spec.parse(JOINT_ROW.format(placement="dh").replace('"revolute"', '"prismatic"').encode(), "test")
    (joint,) = chain.chain_from_spec(robot).joints
    # Standard DH, prismatic: the joint variable adds to d, the translation along z
    # before the a, alpha part; so the frame origin moves by q along the base z axis.
    delta = sp.simplify(_transform(joint, q)[:3, 3] - _transform(joint, 0)[:3, 3])
    assert delta == sp.Matrix([0, 0, q])


def test_unit_normalises():
    assert geometry.unit([3, 4, 0]) == sp.Matrix([sp.Rational(3, 5), sp.Rational(4, 5), 0])
    assert geometry.unit([0, 0, 2]) == sp.Matrix([0, 0, 1])
    already = sp.Matrix([0, 1, 0])
    assert geometry.unit(already) == already
    v = geometry.unit([1, 1, 1])
    assert sp.simplify(sum(e**2 for e in v)) == 1
    assert sp.simplify(v[0] - 1 / sp.sqrt(3)) == 0
    numeric = np.array(geometry.unit([0.3, -1.2, 2.5]).evalf(), dtype=float).ravel()
    np.testing.assert_allclose(numeric, np.array([0.3, -1.2, 2.5]) / np.linalg.norm([0.3, -1.2, 2.5]),
                               rtol=ROUNDING)


def test_translation_and_homogeneous_compose():
    t = geometry.translation(1, 2, 3) * geometry.homogeneous(geometry.rotation_x(sp.pi / 2))
    # A point on the y axis, turned a quarter about x, lands on z, then moves by (1, 2, 3).
    assert t * sp.Matrix([0, 1, 0, 1]) == sp.Matrix([1, 2, 4, 1])
