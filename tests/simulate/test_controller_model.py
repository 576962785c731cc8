"""``simulate --controller-spec`` (ctgen.simulate.controller_model) and the identification loop
closed with it, plant to controller.

planar2: a controller spec with another link mass gives the run of ``--ctrl-param`` with
that mass (a second formulation of the same controller), and a controller spec of other
joints or kinematics is refused in one line. The UR5 (example-robot-data): a payload the
controller does not know; an ``excite`` trajectory logged with noise; ``identify``; the
controller regenerated from the identified spec tracks the true plant as well as the one
that knows the payload, up to what the identified parameters' standard deviations explain,
and far better than the nominal one.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import UR5, assert_input_error, robot_data
from specs import planar2_with

from ctgen import spec
from ctgen.dynamics.chain import chain_from_spec
from ctgen.dynamics.regressor import standard_values
from ctgen.identify import excitation, identification
from ctgen.simulate import closed_loop
from ctgen.simulate.options import from_fields
from ctgen.spec.payload import Payload
from ctgen.verify import pinocchio_reference

#: Two formulations of one controller (compiled-in vs run-time parameters, other code
#: paths) agree to rounding over a run of the closed loop (rad).
SAME_RUN = 1e-9
PAYLOAD = Payload(2.0, (0.0, 0.0, 0.05))  # kg, m: on the UR5's last body, in its joint frame
TORQUE_NOISE = 0.05  # N m, logged torque noise
ANGLE_NOISE = 1e-4  # rad, logged position noise
#: The identified base parameters must lie within this many standard deviations.
SIGMAS = 3.0
#: Above the closed loop's own frequencies (wn = 10 rad/s): the motion under a wrong
#: model is not limited to the excitation's band (docs/identification.md).
CUTOFF_HZ = 10.0
#: The nominal controller's tracking error must exceed the identified one's by this much.
FAR_BELOW = 100.0


def _planar2_variant(tmp_path, old: str, new: str):
    path = tmp_path / "planar2_variant.toml"
    path.write_text(planar2_with(old, new))
    return path


def _run(robot, fields: dict):
    options = from_fields({"timing.mode": "continuous", "timing.duration": 2.0, **fields})
    return closed_loop.simulate_spec(robot, options).block("e")


def test_controller_spec_equals_ctrl_param(tmp_path):
    robot = spec.load("planar2")
    other = spec.load(str(_planar2_variant(tmp_path, "m2 = 1.0 ", "m2 = 1.7 ")))
    by_spec = _run(robot, {"model.spec": other})
    by_param = _run(robot, {"model.params": {"m2": 1.7}})
    assert np.abs(by_spec - by_param).max() < SAME_RUN
    assert np.abs(by_param).max() > 1e3 * SAME_RUN  # the mismatch is seen at all
    assert np.abs(_run(robot, {"model.spec": robot})).max() < np.abs(by_param).max() / 1e3


@pytest.mark.parametrize("controller, message", [
    ("puma560", "has 6 joints, the plant 2"),
    ("a1", "the frame of joint 2"),
])
def test_controller_spec_refused(controller, message, tmp_path, capsys):
    path = "puma560" if controller == "puma560" else str(_planar2_variant(tmp_path, "a1 = 1.0 ", "a1 = 1.1 "))
    out = tmp_path / "run.csv"
    assert_input_error(["simulate", "planar2", "--controller-spec", path, "--csv", str(out)], capsys, message, out)


def test_controller_spec_and_ctrl_param_refused(tmp_path, capsys):
    out = tmp_path / "run.csv"
    assert_input_error(["simulate", "planar2", "--controller-spec", "planar2", "--ctrl-param", "m2=2",
                        "--csv", str(out)], capsys, "--ctrl-param and --controller-spec are alternatives", out)


def _noise_explained(robot, result, reference_path, kp):
    """The tracking error (rad, per joint) that the identified parameters' covariance
    explains: the torque error Y_b (beta_c - beta) of a controller with beta_c ~ N(beta, C)
    drives e'' + kv e' + kp e = M^-1 Y_b (beta_c - beta); critically damped, |e| <= max|a| / kp;
    3 standard deviations of a, M from Pinocchio."""
    model = identification.identification_model(robot)
    samples = identification.samples_from_csv(reference_path, robot.nq, CUTOFF_HZ)
    every = slice(None, None, 20)
    samples = identification.Samples(samples.t[every], samples.q[every], samples.dq[every], samples.ddq[every],
                                     samples.tau[every])
    W = model.stack(samples).reshape(samples.t.size, robot.nq, -1)
    ref = pinocchio_reference.reference_for(pinocchio_reference.without_friction(robot))
    covariance = result.covariance
    level = np.zeros(robot.nq)
    for q, Y in zip(samples.q, W):
        A = np.linalg.solve(ref.M(q), Y)
        level = np.maximum(level, SIGMAS * np.sqrt(np.einsum("ij,jk,ik->i", A, covariance, A)))
    return level / kp


@pytest.mark.slow
def test_ur5_plant_to_controller(tmp_path):
    robot = spec.load(robot_data(UR5))
    true = spec.load(robot_data(UR5), payload=PAYLOAD)
    trajectory = excitation.optimise(robot, excitation.Settings(iterations=8))
    reference = tmp_path / "traj.csv"
    reference.write_text(excitation.csv_text(trajectory, 0.001))
    settings = {"reference.kind": "csv", "reference.file": str(reference), "timing.duration": None,
                "timing.mode": "continuous", "plant.payload": PAYLOAD}

    def worst(controller, noise: dict | None = None):
        options = from_fields({"model.spec": controller, **settings, **(noise or {})})
        result = closed_loop.simulate_spec(robot, options)
        after = result.t >= closed_loop.transient_time(options)
        return result, np.abs(result.block("e")[after]).max(axis=0)

    log, wrong = worst(robot, {"noise.q": [ANGLE_NOISE], "noise.tau": [TORQUE_NOISE], "noise.seed": 1})
    data = tmp_path / "log.csv"
    data.write_text(log.csv_text)
    model = identification.identification_model(robot)
    found = identification.identify(model, identification.samples_from_csv(data, robot.nq, CUTOFF_HZ),
                                    physical=True)
    theta = standard_values(chain_from_spec(true), true.parameter_values)
    true_beta = model.base.projection(robot.parameter_values) @ theta
    assert (np.abs(found.values - true_beta) / found.std).max() < SIGMAS

    identified_path = tmp_path / "ur5_identified.toml"
    identified_path.write_text(identification.spec_text(robot, model.chain, found.physical, "test"))
    _, identified = worst(spec.load(str(identified_path)))
    _, known = worst(true)
    level = _noise_explained(robot, found, data, kp=100.0)
    assert np.all(identified <= known + level), (identified, known, level)
    assert wrong.max() > FAR_BELOW * identified.max()
