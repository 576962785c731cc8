"""A URDF arm's inertial numbers as parameters (theta as p): the nominal p against Pinocchio's
own dynamic parameters of the same URDF, the generated id at other theta against Pinocchio's
rnea with those inertias, a payload kept as its own parameters, the names, and
``ctgen generate URDF --symbolic-params`` listing them."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import UR5, arm_spec, ctgen_env, robot_data

from ctgen import spec
from ctgen.codegen import functions, pipeline
from ctgen.codegen.pipeline import GenerationOptions
from ctgen.common.errors import SpecError
from ctgen.common.verification import EXACT_TOLERANCE, random_states, relative_error
from ctgen.dynamics.inertial_parameters import parameter_names, with_inertial_parameters
from ctgen.dynamics.regressor import BODY_FIELDS, JOINT_FIELDS
from ctgen.spec.payload import Payload, attach
from ctgen.verify import pinocchio_reference

ARMS = ("ur5", "panda", "double_pendulum")
SAMPLES = 20


def _id_function(robot):
    model = pipeline.symbolic_model(robot, GenerationOptions(symbolic_parameters=True))
    return functions.inverse_dynamics_function(model).function


@pytest.mark.parametrize("name", ARMS)
def test_the_nominal_p_is_pinocchios_dynamic_parameters_of_the_urdf(name):
    robot = arm_spec(name)
    theta = np.array([v for _, v in with_inertial_parameters(robot).parameters])
    model = pinocchio_reference.reference_for(robot).model
    expected = np.concatenate([model.inertias[i].toDynamicParameters() for i in range(1, model.njoints)])
    assert relative_error(theta[:10 * robot.nq], expected) < EXACT_TOLERANCE
    viscous = [float(j.viscous) for j in robot.joints]
    assert theta[10 * robot.nq::3].tolist() == viscous


@pytest.mark.parametrize("name", ARMS)
def test_id_at_another_theta_is_pinocchios_rnea_with_those_inertias_plus_friction(name):
    """Every body's ten numbers and every joint's friction changed through p alone; Pinocchio
    is given the same bodies (Inertia.FromDynamicParameters) and its rnea is added the
    friction it does not model. Armature stays 0: the URDFs have none."""
    robot = arm_spec(name)
    parametrised = with_inertial_parameters(robot)
    id_theta = _id_function(parametrised)
    rng = np.random.default_rng(21)
    nominal = np.array([v for _, v in parametrised.parameters])
    n, bodies = robot.nq, 10 * robot.nq
    theta = nominal * rng.uniform(0.5, 1.5, nominal.size)
    theta[bodies::3] = rng.uniform(0, 2, n)        # viscous
    theta[bodies + 1::3] = rng.uniform(0, 1, n)    # Coulomb
    theta[bodies + 2::3] = 0.0                     # armature
    ref = pinocchio_reference.reference_for(robot)
    for i in range(n):
        ref.model.inertias[i + 1] = ref.pin.Inertia.FromDynamicParameters(theta[10 * i:10 * (i + 1)])
    ref.data = ref.model.createData()
    for q, dq, ddq, _ in random_states(n, SAMPLES, seed=22):
        tau = np.array(id_theta(q, dq, ddq, theta)).ravel()
        expected = ref.id(q, dq, ddq) + theta[bodies::3] * dq + theta[bodies + 1::3] * np.sign(dq)
        assert relative_error(tau, expected) < EXACT_TOLERANCE


def test_theta_as_p_reads_no_mass_in_a_denominator():
    """The bodies are the symbols themselves to the recursion (the parallel-axis terms
    cancelled): a body of zero mass in p is fine, no 0/0 in the torque."""
    robot = with_inertial_parameters(arm_spec("ur5"))
    p = np.array([v for _, v in robot.parameters])
    p[0:10] = 0.0  # the shoulder link weighs nothing
    q, dq, ddq, _ = next(random_states(robot.nq, 1, seed=23))
    assert np.isfinite(np.array(_id_function(robot)(q, dq, ddq, p))).all()


def test_a_payload_stays_its_own_parameters_on_top_of_the_arms_theta():
    ur5 = arm_spec("ur5")
    payload = Payload(2.0, (0.01, 0.02, 0.05), (0.01, 0.02, 0.03, 0.001, 0.0, 0.0))
    robot = with_inertial_parameters(attach(ur5, payload, ur5.source, "--payload"))
    names = [k for k, _ in robot.parameters]
    assert names[:10] == [f"payload_{f}" for f in ("mass", "cx", "cy", "cz", "ixx", "iyy", "izz", "ixy", "ixz", "iyz")]
    assert names[10:] == list(parameter_names(ur5))
    # the arm's own theta: the URDF's numbers, not the merged body's
    assert [v for _, v in robot.parameters[10:]] == [v for _, v in with_inertial_parameters(ur5).parameters]
    # a payload of 3.5 kg through p is the compiled-in arm with that payload
    p = np.array([v for _, v in robot.parameters])
    p[0] = 3.5
    heavier = attach(ur5, Payload(3.5, payload.com, payload.inertia), ur5.source, "--payload")
    ours, theirs = _id_function(robot), functions.inverse_dynamics_function(pipeline.symbolic_model(heavier)).function
    for q, dq, ddq, _ in random_states(ur5.nq, 5, seed=24):
        a = np.array(ours(q, dq, ddq, p)).ravel()
        b = np.array(theirs(q, dq, ddq)).ravel()
        assert relative_error(a, b) < EXACT_TOLERANCE


NAMELESS = """<robot name="two">
  <link name="base"/>
  <link name="{first}"><inertial><mass value="2.0"/><inertia ixx="0.03" iyy="0.03" izz="0.002"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0.1 0 0"/><mass value="1.0"/>
    <inertia ixx="0.001" iyy="0.004" izz="0.004"/></inertial></link>
  <joint name="shoulder" type="continuous"><parent link="base"/><child link="{first}"/><axis xyz="0 1 0"/></joint>
  <joint name="elbow" type="continuous"><parent link="{first}"/><child link="tool"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/></joint>
</robot>"""


def _two(first: str):
    from ctgen.spec import urdf

    return urdf.parse(NAMELESS.format(first=first).encode(), "two.urdf")


def test_names_are_link_and_joint_names_or_indices_for_all():
    named = parameter_names(_two("upper"))
    assert named[:10] == tuple(f"upper_{f}" for f in BODY_FIELDS) and named[10] == "tool_m"
    assert named[20:] == tuple(f"{j}_{f}" for j in ("shoulder", "elbow") for f in JOINT_FIELDS)
    # a link whose name is not an identifier: every name takes the index form
    indexed = parameter_names(_two("upper-arm"))
    assert indexed[0] == "body1_m" and indexed[10] == "body2_m" and indexed[20] == "joint1_fv"
    assert len(set(indexed)) == len(indexed) == 26
    # so does a name that would make a parameter name longer than a spec's may be
    assert parameter_names(_two("u" * 126))[0] == "body1_m"


def test_a_toml_spec_keeps_its_own_parameters():
    assert pipeline.generation_spec(spec.load("planar2"), GenerationOptions(symbolic_parameters=True)).parameters \
        == spec.load("planar2").parameters
    with pytest.raises(SpecError, match="only a URDF arm"):
        with_inertial_parameters(spec.load("planar2"))


def test_generate_a_urdf_with_symbolic_params_lists_theta_in_p(tmp_path):
    out = tmp_path / "ur5"
    done = subprocess.run([sys.executable, "-m", "ctgen", "generate", robot_data(UR5), "--symbolic-params",
                           "-o", str(out)], capture_output=True, text=True, env=ctgen_env(), timeout=600)
    assert done.returncode == 0, done.stderr
    header = (out / "ur5.h").read_text()
    assert "#define UR5_NP 78\n" in header
    assert " *   p[0]  shoulder_link_m = 3.7\n" in header
    assert " *   p[75]  wrist_3_joint_fv = 0.0\n" in header
    assert "Regenerate: ctgen generate ur5_robot.urdf --name ur5 --symbolic-params" in header
