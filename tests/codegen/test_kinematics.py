"""Codegen, kinematics: fk, J, Jdot_dq and Lambda against Pinocchio (Panda, UR5, DH arms),
central differences of fk and J, and planar2's closed form; the rotation vector against
scipy; frames from URDF links, TOML joints and ``[tool]``, and their input errors.

Pinocchio and example-robot-data come with the test extra. The SX functions are the ones
the C is generated from; planar2's are also called as compiled C.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PANDA, UR5, assert_input_error, planar2_closed_form_jacobian, robot_data
from scipy.spatial.transform import Rotation
from specs import planar2_with

from ctgen import spec
from ctgen.build import host
from ctgen.codegen import kinematics, pipeline
from ctgen.common.errors import SpecError
from ctgen.common.verification import FD_TOLERANCE, central_difference, derivative_error, relative_error
from ctgen.verify import pinocchio_reference

#: ctgen (SX, products of the chain's transforms) and Pinocchio (its own recursions) are
#: independent double-precision computations of a few hundred flops on O(1) numbers:
#: the issue's 1e-12 relative leaves an order of margin over the 1e-15..1e-14 seen.
PINOCCHIO_KINEMATICS = 1e-12
#: One formula, two evaluations (closed form in numpy against the compiled C): rounding.
CLOSED_FORM = 1e-14
#: A rotation vector from scipy's quaternion route and from ctgen's angle-axis formulas:
#: both near machine precision for angles away from pi, 1e-8 right at pi where the axis
#: is recovered from (1 - cos) a a^T, whose rounding is eps / (1 - cos) relative.
ROTATION_VECTOR = 1e-12
ROTATION_VECTOR_AT_PI = 1e-8
SAMPLES = 30
TOOL = b'\n[tool]\nname = "flange"\nxyz = [0.01, -0.02, 0.15]\nrpy = [0.3, -0.2, 1.1]\n'


def _panda():
    return spec.load(robot_data(PANDA), selection=spec.ChainSelection(tip="panda_hand"))


def _functions(robot, frames):
    model = pipeline.symbolic_model(robot)
    return {f.quantity: f.function for f in kinematics.kinematics_functions(model, frames)}


def _arms():
    return {
        "panda": (_panda, ("panda_hand_tcp", "panda_link4", "panda_link0")),
        "ur5": (lambda: spec.load(robot_data(UR5)), ("tool0", "wrist_2_link", "shoulder_link")),
        "puma560": (lambda: spec.parse(spec.builtin_text("puma560") + TOOL, "puma560+tool"), ("q1", "q3", "q6")),
        "stanford": (lambda: spec.load("stanford"), ("d3", "q5")),
    }


@pytest.fixture(scope="module", params=sorted(_arms()))
def arm(request):
    load, frames = _arms()[request.param]
    robot = load()
    return robot, frames, _functions(robot, frames), pinocchio_reference.reference_for(robot)


def _suffix(robot, frame):
    return "" if frame == robot.tip_frame else f"_{frame}"


def test_fk_J_and_drift_match_pinocchio(arm):
    """framesForwardKinematics, getFrameJacobian and getFrameClassicalAcceleration, both
    LOCAL_WORLD_ALIGNED, at seeded random states, for the tip and three other frames."""
    robot, frames, f, reference = arm
    rng = np.random.default_rng(12)
    worst = {}
    for _ in range(SAMPLES):
        q, dq = rng.uniform(-np.pi, np.pi, robot.nq), rng.uniform(-2, 2, robot.nq)
        for frame in (robot.tip_frame, *frames):
            s = _suffix(robot, frame)
            p, R, J, a = reference.frame(frame, q, dq)
            p_c, R_c = f[f"fk{s}"](q)
            errors = {"p": relative_error(np.array(p_c).ravel(), p), "R": relative_error(R_c, R),
                      "J": relative_error(f[f"J{s}"](q), J),
                      "Jdot_dq": relative_error(np.array(f[f"Jdot_dq{s}"](q, dq)).ravel(), a)}
            if frame == robot.tip_frame:  # the tip's pose and Jacobian in one call
                together = f["fk_J"](q)
                errors["fk_J"] = max(relative_error(np.array(together[0]).ravel(), p),
                                     relative_error(together[1], R), relative_error(together[2], J))
            for key, error in errors.items():
                worst[key] = max(worst.get(key, 0.0), error)
    assert max(worst.values()) < PINOCCHIO_KINEMATICS, worst


def _rotation_rate(R_of_q, q, R):
    """The angular-velocity Jacobian from fk: vee(dR/dq_j R^T) by central differences."""
    dR = central_difference(lambda x: np.array(R_of_q(x)).ravel(order="F"), q)
    columns = []
    for j in range(len(q)):
        W = dR[:, j].reshape(3, 3, order="F") @ R.T
        columns.append([W[2, 1], W[0, 2], W[1, 0]])
    return np.array(columns).T


def test_J_is_the_derivative_of_fk_and_the_drift_that_of_J(arm):
    """Linear rows dp/dq and angular rows vee(dR/dq R^T) by central differences of fk;
    Jdot_dq as (J(q + h dq) - J(q - h dq)) / 2h times dq, independent of CasADi's AD."""
    robot, frames, f, _ = arm
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, dq = rng.uniform(-np.pi, np.pi, robot.nq), rng.uniform(-2, 2, robot.nq)
        for frame in (robot.tip_frame, frames[0]):
            s = _suffix(robot, frame)
            fk, jac = f[f"fk{s}"], f[f"J{s}"]
            p, R = (np.array(v) for v in fk(q))
            J = np.array(jac(q))
            linear = central_difference(lambda x, fk=fk: np.array(fk(x)[0]).ravel(), q)
            assert derivative_error(J[:3], linear, p) < FD_TOLERANCE
            angular = _rotation_rate(lambda x, fk=fk: fk(x)[1], q, R)
            assert derivative_error(J[3:], angular, R) < FD_TOLERANCE
            drift = central_difference(lambda h, jac=jac, q=q, dq=dq: np.array(jac(q + h[0] * dq)) @ dq,
                                       np.zeros(1)).ravel()
            assert derivative_error(np.array(f[f"Jdot_dq{s}"](q, dq)).ravel(), drift, J @ dq) < FD_TOLERANCE


def test_task_inertia_is_the_inverse_of_J_Minv_JT(arm):
    """Lambda against numpy's inverse of J M^-1 J^T with Pinocchio's J and crba M."""
    robot, _, f, reference = arm
    model = pipeline.symbolic_model(robot)
    rows = list(kinematics.task_rows(model))
    rng = np.random.default_rng(8)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, robot.nq)
        J = reference.frame(robot.tip_frame, q, np.zeros(robot.nq))[2][rows]
        expected = np.linalg.inv(J @ np.linalg.solve(reference.M(q), J.T))
        # Lambda's entries grow as 1/sigma_min^2 near singular poses: judged by the residual
        residual = np.array(f["Lambda"](q)) @ (J @ np.linalg.solve(reference.M(q), J.T)) - np.eye(len(rows))
        assert np.abs(residual).max() < 1e-9 * np.linalg.cond(expected), np.abs(residual).max()


def test_planar2_closed_form(planar2_dir, planar2_spec):
    """x = a1 c1 + a2 c12, y = a1 s1 + a2 s12, z = 0; J its derivative; w = dq1 + dq2 about
    z; compiled C."""
    lib = host.load_library(planar2_dir, "planar2", ("fk", "J", "Jdot_dq"))
    a1, a2 = (dict(planar2_spec.parameters)[k] for k in ("a1", "a2"))
    rng = np.random.default_rng(2)
    for _ in range(50):
        q, dq = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-2, 2, 2)
        c1, s1, c12, s12 = np.cos(q[0]), np.sin(q[0]), np.cos(q.sum()), np.sin(q.sum())
        p, R = lib.fk(q)
        reach = a1 + a2  # the size of the terms summed, which cancel near the base
        assert relative_error(p, [a1 * c1 + a2 * c12, a1 * s1 + a2 * s12, 0], reach) < CLOSED_FORM
        assert relative_error(R, [[c12, -s12, 0], [s12, c12, 0], [0, 0, 1]]) < CLOSED_FORM
        assert relative_error(lib.J(q), planar2_closed_form_jacobian(q, a1, a2), reach) < CLOSED_FORM
        w = dq.sum()
        drift = [-a1 * c1 * dq[0] ** 2 - a2 * c12 * w ** 2, -a1 * s1 * dq[0] ** 2 - a2 * s12 * w ** 2, 0, 0, 0, 0]
        assert relative_error(lib.Jdot_dq(q, dq), drift, reach * w ** 2 + a1 * dq[0] ** 2) < CLOSED_FORM


def test_task_rows():
    """Six rows from 6 joints on; fewer joints: the position rows that are not zero."""
    assert kinematics.task_rows(pipeline.symbolic_model(spec.load("planar2"))) == (0, 1)
    assert kinematics.task_rows(pipeline.symbolic_model(spec.load("puma560"))) == tuple(range(6))


def test_rotation_vector_matches_scipy():
    import casadi as ca

    R = ca.SX.sym("R", 3, 3)
    log = ca.Function("log", [R], [kinematics.rotation_vector(R)])
    rng = np.random.default_rng(4)
    axes = rng.normal(size=(60, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    angles = np.concatenate([rng.uniform(0, np.pi, 40), [0, 1e-9, 1e-5, 2e-4, np.pi / 2, 2.0, 3.0, 3.14159],
                             np.pi - np.array([1e-3, 1e-6, 1e-9, 0, 0, 0, 0, 0, 0, 0, 0, 0])])
    for axis, angle in zip(axes, angles):
        vector = axis * angle
        matrix = Rotation.from_rotvec(vector).as_matrix()
        got = np.array(log(matrix)).ravel()
        if np.pi - angle < 1e-6:  # at pi, axis and -axis are the same rotation
            assert min(np.abs(got - vector).max(), np.abs(got + vector).max()) < ROTATION_VECTOR_AT_PI
        else:
            assert np.abs(got - vector).max() < ROTATION_VECTOR, (angle, got, vector)


def test_frames_of_specs():
    """A URDF's links, fixed frames merged away for dynamics included; a TOML spec's joints
    and its [tool], which becomes the tip."""
    panda = _panda()
    assert panda.tip_frame == "panda_hand"
    assert {"panda_link8", "panda_hand_tcp", "panda_leftfinger"} <= {f.name for f in panda.frames}
    assert panda.frame("panda_hand_tcp").body == 6
    puma = spec.parse(spec.builtin_text("puma560") + TOOL, "puma560+tool")
    assert puma.tip_frame == "flange" and [f.name for f in puma.frames][-2:] == ["q6", "flange"]
    assert spec.load("puma560").tip_frame == "q6"


@pytest.mark.parametrize("tool, field, message", [
    (b'[tool]\nxyz = [0, 0]\n', "tool.xyz", "list of 3 numbers"),
    (b'[tool]\nname = "my tool"\n', "tool.name", "cannot be part of a C function name"),
    (b'[tool]\nname = "theta2"\n', "tool.name", "already names a joint's frame"),
    (b'[tool]\noffset = 1\n', "tool.offset", "unknown key"),
    (b'tool = 3\n', "tool", "must be a table"),
    (b'[tool]\nrpy = ["nope", 0, 0]\n', "tool.rpy[0]", ""),
])
def test_bad_tool_tables(tool, field, message):
    text = spec.builtin_text("planar2")
    if tool.startswith(b"tool ="):
        text = tool + text
    else:
        text += b"\n" + tool
    with pytest.raises(SpecError) as caught:
        spec.parse(text, "bad.toml")
    assert caught.value.field == field and message in str(caught.value)
    assert "\n" not in str(caught.value)


def test_unknown_frame_is_an_input_error(tmp_path, capsys):
    out = tmp_path / "out"
    assert_input_error(["generate", "planar2", "-o", str(out), "--frame", "nonesuch"], capsys,
                       "--frame: no frame named 'nonesuch'", out)


def test_frame_option_emits_the_frame(tmp_path):
    code = pipeline.generate(spec.load("planar2"), pipeline.GenerationOptions(frames=("theta1",)))
    assert {"fk_theta1", "J_theta1", "Jdot_dq_theta1"} <= set(code.quantities)
    assert "--frame theta1" in code.files["planar2.h"]


def test_a_hostile_frame_name_reaches_the_header_only_escaped():
    """The tip frame's name (a joint's, free text) is quoted in the header's comments
    through c_comment: it cannot close the comment."""
    text = planar2_with('name = "theta2"', 'name = "*/ int injected; /*"').encode()
    header = pipeline.generate(spec.parse(text, "hostile.toml")).files["planar2.h"]
    assert "int injected" in header and "*/ int injected" not in header


def test_a_frame_whose_function_takes_a_tip_functions_name_is_refused(tmp_path, capsys):
    """A joint named J and --frame J: the header declared <r>_fk_J twice (the tip's pose
    with J, and frame J's pose) with one source file (issue 23); the names are unique by
    construction now, or the frame is refused with one line."""
    path = tmp_path / "jointj.toml"
    path.write_text(planar2_with('name = "theta1"', 'name = "J"'))
    out = tmp_path / "out"
    assert_input_error(["generate", str(path), "-o", str(out), "--frame", "J"], capsys,
                       "its function planar2_fk_J would have the name of the tip's function", out)
    code = pipeline.generate(spec.load(str(path)))
    assert len(code.quantities) == len(set(code.quantities))
