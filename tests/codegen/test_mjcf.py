"""Codegen, MJCF: the arms ctgen writes or prepares for MuJoCo are the arms ctgen derives.

MuJoCo (the ``mujoco`` wheel, a test dependency) is the independent reference here: its
composite-rigid-body M (``mj_fullM``) and recursive bias forces (``qfrc_bias``) of the
exported MJCF, or of a URDF read by MuJoCo's own parser, against the generated M and N.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from conftest import DOUBLE_PENDULUM, UR5, robot_data
from specs import planar2_with
from test_hostile_names import CORPUS, toml_string

from ctgen import spec
from ctgen.build import host
from ctgen.build.cache import cached_generation
from ctgen.codegen import mjcf
from ctgen.common.errors import SpecError
from ctgen.common.verification import EXACT_TOLERANCE, relative_error
from ctgen.verify import validate

mujoco = pytest.importorskip("mujoco")
from ctgen.simulate.mujoco_plant import mujoco_arm  # noqa: E402 (after the skip: it imports mujoco)


def worst_errors(robot: spec.RobotSpec) -> tuple[float, float]:
    """Worst relative errors of the generated M and N against MuJoCo's at 50 seeded states
    (``validate --against mujoco``, whose report must pass: id, fd and G too)."""
    report = validate.validate_against_mujoco(robot, samples=50)
    assert report.passed, report.table()
    worst = {c.quantity: c.worst for c in report.checks}
    return worst["M"], worst["N"]


@pytest.mark.parametrize("name", ["planar2", "puma560", "stanford"])
def test_every_built_in_chain_agrees_with_mujoco(name):
    worst_m, worst_n = worst_errors(spec.load(name))
    assert worst_m < EXACT_TOLERANCE and worst_n < EXACT_TOLERANCE, (worst_m, worst_n)


def test_a_wrong_mass_in_the_mjcf_is_caught():
    """The comparison can fail: MuJoCo's model of a link 10 % heavier disagrees."""
    robot = spec.load("planar2")
    arm = mujoco_arm(robot, 1e-3, parameters={"m2": 1.1})
    lib = host.load_library(cached_generation(robot)[0], robot.name, ["M"])
    q = np.array([0.3, -0.7])
    assert relative_error(lib.M(q), arm.terms(q, np.zeros(2))[0]) > 0.01


def test_a_locked_urdf_joint_is_fixed_at_its_value():
    """UR5 with the elbow locked at 0.3 rad: the copy MuJoCo reads has the elbow fixed
    with the lock folded into its origin, and the arm is ctgen's 5-joint chain."""
    robot = spec.load(robot_data(UR5), selection=spec.ChainSelection(locks={"elbow_joint": 0.3}, friction=False))
    worst_m, worst_n = worst_errors(robot)
    assert robot.nq == 5 and worst_m < EXACT_TOLERANCE and worst_n < EXACT_TOLERANCE, (worst_m, worst_n)


def test_friction_damping_and_armature_map_to_mujoco_joints():
    text = planar2_with('mass = "m2"', 'mass = "m2"\nviscous = 0.25\ncoulomb = 0.5\narmature = 0.125')
    path_spec = spec.toml.parse(text.encode(), "planar2_friction.toml", None, "planar2_friction.toml")
    model = mujoco.MjModel.from_xml_string(mjcf.chain_mjcf(path_spec, 1e-3))
    joint = model.joint("theta2")
    assert model.dof_damping[joint.dofadr[0]] == 0.25
    assert model.dof_frictionloss[joint.dofadr[0]] == 0.5
    assert model.dof_armature[joint.dofadr[0]] == 0.125


def test_urdf_friction_follows_the_selection(tmp_path):
    """A URDF's <dynamics damping friction> reach MuJoCo's damping and frictionloss as
    MuJoCo's parser reads them, and --no-friction drops them from the copy it reads."""
    path = tmp_path / "pendulum.urdf"
    path.write_bytes(re.sub(rb"<dynamics[^>]*>", b'<dynamics damping="0.25" friction="0.5"/>',
                            Path(robot_data(DOUBLE_PENDULUM)).read_bytes()))
    for friction in (True, False):
        robot = spec.load(str(path), selection=spec.ChainSelection(friction=friction))
        model = mujoco_arm(robot, 1e-3).model
        assert list(model.dof_damping) == [0.25 * friction] * 2
        assert list(model.dof_frictionloss) == [0.5 * friction] * 2
        root = ET.fromstring(mjcf.prepared_urdf(robot, keep_collision=False))
        assert root.find("link/visual") is None and root.find("link/collision") is None
        assert root.find("mujoco/compiler").get("balanceinertia") == "false"


def test_a_urdf_changed_after_loading_is_refused(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_bytes(Path(robot_data(DOUBLE_PENDULUM)).read_bytes())
    robot = spec.load(str(path))
    path.write_bytes(path.read_bytes().replace(b"<mass value=\"", b"<mass value=\"1"))
    with pytest.raises(SpecError, match="changed since ctgen read it"):
        mjcf.prepared_urdf(robot, keep_collision=False)


def test_explicit_dynamics_have_no_bodies():
    with pytest.raises(SpecError, match=r"\[dynamics\].*no bodies"):
        mjcf.chain_mjcf(spec.load("egeland3"), 1e-3)


@pytest.mark.parametrize("entry", [e for e in CORPUS if e.clean], ids=lambda e: e.id)
def test_hostile_joint_names_reach_mujoco_intact(entry):
    """Every legal joint name of the hostile corpus is written through xml_attribute:
    MuJoCo's parser reads the document and gives back exactly that name."""
    text = planar2_with('name = "theta2"', f"name = {toml_string(entry.text)}")
    robot = spec.toml.parse(text.encode(), "hostile.toml", None, "hostile.toml")
    document = mjcf.chain_mjcf(robot, 1e-3)
    model = mujoco.MjModel.from_xml_string(document)
    assert model.joint(1).name == entry.text
    assert len(ET.fromstring(document).findall(".//body")) == 2


def test_quaternions_are_the_rotations():
    rng = np.random.default_rng(3)
    for _ in range(200):
        rotation, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        rotation *= np.sign(np.linalg.det(rotation))
        w, x, y, z = mjcf._quaternion(rotation)
        back = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
        assert np.abs(back - rotation).max() < 1e-14


def test_parameters_of_the_plant_change_the_mjcf_only_where_named():
    robot = spec.load("planar2")
    assert mjcf.chain_mjcf(robot, 1e-3, {"m2": 1.0}) == mjcf.chain_mjcf(robot, 1e-3)
    with pytest.raises(SpecError, match="no parameter 'mass'"):
        mjcf.chain_mjcf(robot, 1e-3, {"mass": 2.0})


MESHED_ARM = """<robot name="meshed">
  <link name="base"/>
  <link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="2.0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><mesh filename="package://meshed/{mesh}"/></geometry></collision></link>
  <joint name="shoulder" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/></joint>
</robot>
"""


@pytest.mark.parametrize("special", ["fifo", "device"])
def test_a_mesh_that_is_no_regular_file_is_dropped_not_opened(tmp_path, special):
    """MuJoCo's loader opened a FIFO named as a collision mesh and waited for a writer for
    ever (export --mjcf, --plant mujoco); a device it would read. Such a mesh is left out of
    the copy MuJoCo reads (contacts are off: meshes only draw), as a missing one is."""
    import os
    import subprocess
    import sys

    from conftest import ctgen_env

    if special == "fifo":
        os.mkfifo(tmp_path / "trap.stl")
    else:
        os.symlink("/dev/zero", tmp_path / "trap.stl")
    urdf = tmp_path / "meshed.urdf"
    urdf.write_text(MESHED_ARM.format(mesh="trap.stl"))
    out = tmp_path / "meshed.xml"
    done = subprocess.run([sys.executable, "-m", "ctgen", "export", str(urdf), "--mjcf", str(out)],
                          capture_output=True, text=True, env=ctgen_env(), timeout=120)
    assert done.returncode == 0, done.stderr
    assert "trap.stl" not in out.read_text()
    root = ET.fromstring(mjcf.prepared_urdf(spec.load(str(urdf)), keep_collision=True))
    assert root.find("link/collision") is None
