"""URDF input: chain selection, merging of fixed links, locks, friction, and every error."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from conftest import PANDA, UR5, robot_data

from ctgen import commands, spec
from ctgen.common.errors import SpecError
from ctgen.spec import urdf
from ctgen.verify.numeric_reference import NewtonEuler


def _panda(**selection):
    return spec.load(robot_data(PANDA), selection=spec.ChainSelection(tip="panda_hand", **selection))


def test_panda_chain_with_hand_and_fingers_merged():
    robot = _panda()
    assert robot.name == "panda" and robot.nq == 7
    assert [j.name for j in robot.joints] == [f"panda_joint{i}" for i in range(1, 8)]
    # link 7 carries link 8 (0 kg), the hand (0.73 kg) and both fingers (0.015 kg each)
    assert float(robot.joints[6].mass) == pytest.approx(0.735522 + 0.73 + 2 * 0.015, rel=1e-15)
    assert float(robot.joints[0].viscous) == 0.003
    assert robot.joints[0].lower == -2.8973 and robot.joints[0].effort == 87.0
    assert robot.load_options == ("--tip panda_hand",)


def test_exact_right_angles_are_snapped():
    robot = _panda()
    origin = robot.joints[1].origin_matrix  # rpy = -1.5707963267948966 0 0
    assert origin[:3, :3] == sp.Matrix([[1, 0, 0], [0, 0, 1], [0, -1, 0]])


def test_default_tip_is_ambiguous_for_the_panda_and_unique_for_the_ur5():
    with pytest.raises(SpecError, match="choose one with --tip .*panda_leftfinger"):
        spec.load(robot_data(PANDA))
    ur5 = spec.load(robot_data(UR5))
    assert ur5.nq == 6 and ur5.joints[-1].name == "wrist_3_joint"


def test_no_friction_and_locks():
    assert float(_panda(friction=False).joints[0].viscous) == 0
    ur5 = spec.load(robot_data(UR5), selection=spec.ChainSelection(locks={"elbow_joint": 0.3}))
    assert [j.name for j in ur5.joints] == ["shoulder_pan_joint", "shoulder_lift_joint", "wrist_1_joint",
                                           "wrist_2_joint", "wrist_3_joint"]


TWO_LINKS = """<robot name="Two-Link Arm!">
  <link name="base"/>
  <link name="upper"><inertial><origin xyz="0 0 0.2"/><mass value="2.0"/>
    <inertia ixx="0.03" iyy="0.03" izz="0.002"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0.1 0 0" rpy="0 0 1.5707963267948966"/><mass value="1.0"/>
    <inertia ixx="0.001" iyy="0.004" izz="0.004"/></inertial></link>
  <joint name="shoulder" type="continuous"><parent link="base"/><child link="upper"/>
    <axis xyz="0 1 0"/><dynamics damping="0.2" friction="0.05"/></joint>
  <joint name="tool_mount" type="fixed"><parent link="upper"/><child link="tool"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/></joint>
  {extra}
</robot>"""


def _two_links(extra=""):
    return urdf.parse(TWO_LINKS.format(extra=extra).encode(), "two.urdf")


def test_fixed_link_merges_by_the_parallel_axis_theorem():
    robot = _two_links()
    assert robot.name == "two_link_arm" and robot.nq == 1  # "Two-Link Arm!": runs of others as one _
    joint = robot.joints[0]
    assert joint.lower is None  # continuous
    assert float(joint.viscous) == 0.2 and float(joint.coulomb) == 0.05
    # by hand: masses 2 at (0, 0, 0.2) and 1 at (0.1, 0, 0.4) -> com (1/30, 0, 0.8/3)
    com = np.array([float(c) for c in joint.com])
    np.testing.assert_allclose(com, [0.1 / 3, 0, 0.8 / 3], rtol=1e-15)
    # the tool's inertia turned 90 deg about z swaps ixx and iyy: diag(0.004, 0.001, 0.004)
    d1, d2 = np.array([0, 0, 0.2]) - com, np.array([0.1, 0, 0.4]) - com
    shift = lambda m, d: m * (d @ d * np.eye(3) - np.outer(d, d))  # noqa: E731
    expected = np.diag([0.03, 0.03, 0.002]) + shift(2.0, d1) + np.diag([0.004, 0.001, 0.004]) + shift(1.0, d2)
    np.testing.assert_allclose(np.array(joint.inertia.evalf(), float), expected, atol=1e-17)


def test_merged_pendulum_has_the_closed_form_gravity_torque():
    """One 3 kg body turning about y under gravity -z. Rotating by q moves its centre of mass
    (x, 0, z) to height z' = -x sin q + z cos q, so P = m g z' and G = dP/dq = -m g (x cos q + z sin q)."""
    robot = _two_links()
    ne = NewtonEuler(robot)
    m, g, x, z = 3.0, 9.81, 0.1 / 3, 0.8 / 3
    for q in (0.0, 0.4, -1.1):
        assert ne.gravity_terms([q])[0] == pytest.approx(-m * g * (x * np.cos(q) + z * np.sin(q)), rel=1e-12)


@pytest.mark.parametrize("extra, field, message", [
    ('<link name="free"/><joint name="fly" type="floating"><parent link="tool"/><child link="free"/></joint>',
     "joint[fly]", "floating joints are not supported"),
    ('<link name="slide"/><joint name="plane" type="planar"><parent link="tool"/><child link="slide"/></joint>',
     "joint[plane]", "planar joints are not supported"),
    ('<joint name="loop" type="fixed"><parent link="base"/><child link="tool"/></joint>',
     "link[tool]", "closed kinematic loops"),
    ('<link name="ghost"/><joint name="wrist" type="revolute"><parent link="tool"/><child link="ghost"/>'
     '<axis xyz="0 0 1"/></joint>', "link[ghost]", "no link of its body has an <inertial>"),
    ('<link name="bad"><inertial><mass value="-1"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>'
     '<joint name="j2" type="revolute"><parent link="tool"/><child link="bad"/><axis xyz="0 0 1"/></joint>',
     "link[bad].inertial.mass", "must be >= 0"),
    ('<link name="bad"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="5"/></inertial></link>'
     '<joint name="j2" type="revolute"><parent link="tool"/><child link="bad"/><axis xyz="0 0 1"/></joint>',
     "link[bad].inertial.inertia", "triangle inequality"),
    ('<link name="bad"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>'
     '<joint name="j2" type="revolute"><parent link="tool"/><child link="bad"/><axis xyz="0 0 0"/></joint>',
     "joint[j2].axis@xyz", "zero length"),
    ('<link name="bad"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>'
     '<joint name="j2" type="revolute"><parent link="tool"/><child link="bad"/><origin xyz="0 nan 0"/>'
     '<axis xyz="0 0 1"/></joint>', "joint[j2].origin@xyz", "must be finite"),
    ('<joint name="j3" type="revolute"><parent link="tool"/><child link="nowhere"/></joint>',
     "joint[j3]", "not defined"),
    # a repeated element: urdfdom reads the first, MuJoCo refuses the file; ctgen took the first
    ('<link name="bad"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>'
     '<joint name="j2" type="revolute"><parent link="tool"/><child link="bad"/><axis xyz="0 0 1"/>'
     '<dynamics damping="0.5"/><dynamics damping="9"/></joint>', "joint[j2].dynamics", "appears 2 times"),
    ('<link name="bad"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>'
     '<joint name="j2" type="revolute"><parent link="tool"/><child link="bad"/><axis xyz="0 0 1"/>'
     '<origin xyz="0 0 1"/><origin xyz="0 0 5"/></joint>', "joint[j2].origin", "appears 2 times"),
    ('<link name="bad"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial>'
     '<inertial><mass value="7"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>'
     '<joint name="j2" type="revolute"><parent link="tool"/><child link="bad"/><axis xyz="0 0 1"/></joint>',
     "link[bad].inertial", "appears 2 times"),
    ('<link name="bad"><inertial><mass value="1"/><mass value="2"/><inertia ixx="1" iyy="1" izz="1"/></inertial>'
     '</link><joint name="j2" type="revolute"><parent link="tool"/><child link="bad"/><axis xyz="0 0 1"/></joint>',
     "link[bad].inertial.mass", "appears 2 times"),
    # reversed limits: every range check and the task-space posture's search would read an empty range
    ('<link name="bad"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>'
     '<joint name="j2" type="revolute"><parent link="tool"/><child link="bad"/><axis xyz="0 0 1"/>'
     '<limit lower="1.5" upper="-1.5" effort="1" velocity="1"/></joint>', "joint[j2].limit",
     "lower 1.5 is above upper -1.5"),
])
def test_urdf_errors_name_the_element(extra, field, message):
    with pytest.raises(SpecError) as error:
        _two_links(extra)
    assert error.value.field == field and message in error.value.problem


def test_urdf_selection_errors():
    with pytest.raises(SpecError, match="no link named 'hand'"):
        spec.load(robot_data(PANDA), selection=spec.ChainSelection(tip="hand"))
    with pytest.raises(SpecError, match="no joint named 'elbow'"):
        spec.load(robot_data(UR5), selection=spec.ChainSelection(locks={"elbow": 0.0}))
    with pytest.raises(SpecError, match="malformed XML"):
        urdf.parse(b"<robot><link></robot>", "broken.urdf")


def test_urdf_error_on_the_command_line_is_one_line_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.urdf"
    bad.write_text(TWO_LINKS.format(extra='<link name="x"/><joint name="f" type="floating">'
                                          '<parent link="tool"/><child link="x"/></joint>'))
    assert commands.main(["generate", str(bad), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.urdf: joint[f]: floating joints are not supported" in err[0]
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_generate_panda_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "panda"
    assert commands.main(["generate", robot_data(PANDA), "--tip", "panda_hand", "-o", str(out)]) == 0
    header = (out / "panda.h").read_text()
    assert "#define PANDA_NQ 7" in header
    assert "Regenerate: ctgen generate panda.urdf --name panda --tip panda_hand" in header


@pytest.mark.parametrize("character", ["\ufffe", "\uffff", "\ufdd0", "\U0010ffff"])
def test_a_noncharacter_in_a_name_is_refused_at_load(character):
    """U+FFFE in a joint's name was accepted, written into MJCF literally, looked up by
    MuJoCo as -1 and the last joint driven instead (issue 23): refused when read, in a
    URDF's names and a TOML spec's alike."""
    hostile = TWO_LINKS.replace('joint name="shoulder"', f'joint name="sh{character}"').encode()
    # XML cannot carry U+FFFE and U+FFFF at all: the parser refuses those files itself
    with pytest.raises(SpecError, match="a noncharacter" if character not in "\ufffe\uffff" else None):
        urdf.parse(hostile, "two.urdf")
    with pytest.raises(SpecError, match="a noncharacter"):
        spec.parse(spec.builtin_text("planar2").replace(b'name = "theta1"',
                                                        f'name = "t{character}"'.encode()), "bad.toml")
