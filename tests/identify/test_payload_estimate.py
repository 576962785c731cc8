"""``ctgen identify --payload-only`` (ctgen.identify.payload): the arm known, a payload's
mass, centre of mass and inertia from a log.

The arm is the Stanford arm (built-in, standard DH), held out: docs/identification.md's
identification examples and tests/identify/test_identify.py use planar2 and the UR5, never
it. Its flange frame (link frame 6) lies 0.263 m out along joint 6's axis, so a payload
given in it is not in the regressor's joint frame, and the conversion is exercised. The
plant carries PAYLOAD, which the spec does not know; ``ctgen excite stanford`` gives the
reference; the C runtime runs the nominal controller on that plant for 10 s and logs the
torques with noise. Exact data come from Pinocchio (an independent rigid-body
implementation) with the payload appended by its own inertia algebra.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from conftest import REPO, assert_input_error

from ctgen import commands, spec
from ctgen.common.errors import SpecError
from ctgen.identify import identification, payload
from ctgen.spec.payload import Payload
from ctgen.verify import pinocchio_reference

#: The plant's payload on link 6, in its (flange) frame: kg, m, kg m^2 about its centre.
PAYLOAD = Payload(2.5, (0.02, -0.03, 0.1), (0.01, 0.012, 0.008, 0.001, 0.0, 0.0))
TRUE = np.array(PAYLOAD.values)
TORQUE_NOISE = 0.05  # N m (N on the prismatic joint), std of the logged torques' noise
SECONDS = 10.0  # s of the excitation trajectory (one period), logged every 1 ms
#: The log's q and dq carry no noise (only tau does), so the derivative filter need only pass
#: the closed loop's own motion: the nominal controller, not knowing the payload, moves the
#: wrist faster than the excitation's 0.5 Hz, and the default 5 Hz bends those accelerations
#: (measured: joint 1's torque residual 0.46 N m against the noise's 0.05); at 50 Hz the
#: residual is the noise.
CUTOFF_HZ = "50"
#: The issue's requirement on the mass (relative).
MASS_TOLERANCE = 0.05
#: On the centre of mass (m): an error that moves the payload's weight's torque by at most the
#: torque noise, sigma_tau / (m g) = 0.05 / (2.5 * 9.81) = 2 mm.
COM_TOLERANCE = TORQUE_NOISE / (PAYLOAD.mass * 9.81)
#: Every estimate within this many of its standard deviations (for 10 Gaussian numbers the
#: chance that one lies beyond is 6e-4: std too small by 2.5 times fail), and the standard
#: deviations not inflated: the RMS of the normalised errors above NORMALISED_RMS_MIN (for
#: 10 such numbers below it with probability 1e-4: std 2.5 times too large fail).
SIGMAS = 4.0
NORMALISED_RMS_MIN = 0.3
#: Exact data: the payload's numbers to this, relative to the mass, the offset's length and
#: the largest moment of inertia.
EXACT = 1e-6
#: The controller regenerated from the written spec must track the true plant this much
#: better than the nominal one that made the log.
FAR_BELOW = 100.0
PLANAR2_LOG = REPO / "docs" / "examples" / "planar2_log.csv"


@pytest.fixture(scope="module")
def trajectory(tmp_path_factory):
    """``ctgen excite stanford``'s trajectory: t, qr<i>, dqr<i>, ddqr<i> (exact samples)."""
    path = tmp_path_factory.mktemp("excite") / "traj.csv"
    assert commands.main(["excite", "stanford", "-o", str(path)]) == 0
    return path


def _simulate(spec_name: str, trajectory, csv, *extra) -> None:
    argv = ["simulate", spec_name, "--plant-payload", PAYLOAD.option(), "--trajectory", "csv",
            "--trajectory-file", str(trajectory), "--timing", "continuous", "--duration", str(SECONDS),
            "--csv", str(csv), *extra]
    assert commands.main(argv) == 0


@pytest.fixture(scope="module")
def noisy_log(trajectory, tmp_path_factory):
    """The C runtime's log of the nominal controller on the plant with PAYLOAD, torques noisy."""
    path = tmp_path_factory.mktemp("log") / "log.csv"
    _simulate("stanford", trajectory, path, "--noise-tau", str(TORQUE_NOISE), "--seed", "1")
    return path


def _columns(path, prefix: str, n: int = 6) -> np.ndarray:
    table = np.genfromtxt(path, delimiter=",", names=True)
    return np.column_stack([table[f"{prefix}{i + 1}"] for i in range(n)])


def _estimated(argv, out) -> dict:
    assert commands.main(["identify", *argv, "--payload-only", "--json", str(out)]) == 0
    return json.loads(out.read_text())


def _numbers(result: dict) -> tuple[np.ndarray, np.ndarray]:
    """The ten numbers and their std from the JSON's ``payload``."""
    p = result["payload"]
    values = [p["mass"]["value"], *p["com"]["value"], *p["inertia"]["value"]]
    std = [p["mass"]["std"], *p["com"]["std"], *p["inertia"]["std"]]
    return np.array(values), np.array(std)


def test_a_payload_the_spec_does_not_know_is_recovered_from_a_noisy_log(noisy_log, tmp_path, capsys):
    result = _estimated(["stanford", str(noisy_log), "--cutoff", CUTOFF_HZ], tmp_path / "p.json")
    values, std = _numbers(result)
    assert result["estimated"] == ["mass", "com", "inertia"] and result["note"] is None
    assert abs(values[0] - PAYLOAD.mass) < MASS_TOLERANCE * PAYLOAD.mass
    assert np.linalg.norm(values[1:4] - TRUE[1:4]) < COM_TOLERANCE
    normalised = (values - TRUE) / std
    assert np.abs(normalised).max() < SIGMAS, normalised
    assert np.sqrt(np.mean(normalised ** 2)) > NORMALISED_RMS_MIN, normalised
    assert std[0] < 0.01 * PAYLOAD.mass  # the std says something
    # the residual is the noise: nothing of the plant is left unexplained
    assert np.allclose(result["residual_rms"], TORQUE_NOISE, rtol=0.1)
    assert result["physical_problem"] is None and result["link"] == "q6"
    out = capsys.readouterr().out
    assert "payload on the body of q6" in out and f"--payload {values[0]:.6g}," in out


def test_the_written_spec_carries_the_payload_to_simulate(noisy_log, trajectory, tmp_path):
    """-o writes the arm with the estimate as its [payload]: the spec loads with it, and its
    controller, on the true plant, tracks far better than the nominal one that made the log."""
    out = tmp_path / "stanford_payload.toml"
    result = _estimated(["stanford", str(noisy_log), "--cutoff", CUTOFF_HZ, "-o", str(out)], tmp_path / "p.json")
    written = spec.load(str(out))
    assert written.payload is not None and written.payload.link == "q6"
    assert np.allclose(written.payload.values, _numbers(result)[0], rtol=1e-12, atol=1e-15)
    assert [j.name for j in written.joints] == [j.name for j in spec.load("stanford").joints]
    rerun = tmp_path / "rerun.csv"
    _simulate(str(out), trajectory, rerun)
    t = np.genfromtxt(noisy_log, delimiter=",", names=True)["t"]
    after = t >= 1.0
    nominal = np.abs(_columns(noisy_log, "e")[after]).max()
    regenerated = np.abs(_columns(rerun, "e")[after]).max()
    assert regenerated * FAR_BELOW < nominal, (regenerated, nominal)


def test_the_specs_own_payload_is_replaced_not_added(noisy_log, tmp_path):
    """A spec that carries an old tool (--payload 1): the arm is the spec without it."""
    result = _estimated(["stanford", "--payload", "1", str(noisy_log), "--cutoff", CUTOFF_HZ], tmp_path / "p.json")
    assert abs(result["payload"]["mass"]["value"] - PAYLOAD.mass) < MASS_TOLERANCE * PAYLOAD.mass


# -- exact data: Pinocchio -------------------------------------------------------------


def _dh_after(row: dict, values: dict):
    """The DH transform after the motion, Rz(theta) Tz(d) Tx(a) Rx(alpha): where link frame
    i sits in joint frame i (the frame Pinocchio's model of a DH spec gives body i)."""
    a, alpha, d, theta = (float(row[k].subs(values)) for k in ("a", "alpha", "d", "theta"))
    rz = np.array([[np.cos(theta), -np.sin(theta), 0], [np.sin(theta), np.cos(theta), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, np.cos(alpha), -np.sin(alpha)], [0, np.sin(alpha), np.cos(alpha)]])
    return rz @ rx, rz @ np.array([a, 0.0, d])


def _exact_samples(trajectory, load: Payload, moving=None) -> identification.Samples:
    """States sampled exactly from the excitation (joints not in ``moving`` held at their
    start) and Pinocchio's torques of the arm carrying ``load`` on link 6."""
    robot = spec.load("stanford")
    ref = pinocchio_reference.reference_for(robot)
    pin = ref.pin
    rotation, offset = _dh_after(robot.joints[-1].dh, robot.parameter_values)
    ref.model.appendBodyToJoint(ref.model.njoints - 1, pin.Inertia(load.mass, np.array(load.com), load.inertia_matrix),
                                pin.SE3(rotation, offset))
    ref.data = ref.model.createData()
    t = np.genfromtxt(trajectory, delimiter=",", names=True)["t"]
    q, dq, ddq = (_columns(trajectory, prefix) for prefix in ("qr", "dqr", "ddqr"))
    if moving is not None:
        still = [i for i in range(6) if i not in moving]
        q[:, still], dq[:, still], ddq[:, still] = q[0, still], 0.0, 0.0
    tau = np.array([ref.id(*state) for state in zip(q, dq, ddq)])
    return identification.Samples(t, q, dq, ddq, tau)


def _relative_errors(values: np.ndarray, true: np.ndarray) -> np.ndarray:
    """|values - true| relative to the mass, the offset's length, the largest moment (the
    first 4 or all 10 numbers)."""
    scale = np.array([true[0], *[np.linalg.norm(true[1:4])] * 3, *[np.abs(true[4:]).max(initial=0.0)] * 6])
    return np.abs(values - true) / scale[:len(true)]


def test_exact_data_give_the_payload_to_1e_6(trajectory):
    """Exact accelerations (the trajectory's own, not differentiated) and Pinocchio's torques:
    all ten numbers, in the flange frame, about the centre of mass."""
    model = payload.payload_model(spec.load("stanford"))
    found = payload.estimate_payload(model, _exact_samples(trajectory, PAYLOAD))
    assert found.inertia_estimated and found.problem is None
    errors = _relative_errors(found.values, TRUE)
    assert errors.max() < EXACT, errors
    assert found.residual_rms.max() < 1e-9


def test_the_base_turning_alone_gives_mass_and_centre_only(trajectory):
    """Only joint 1 (the vertical base axis) moves: the payload turns about one fixed axis,
    and only its inertia about that axis and two products reach the torques, so the inertia
    is not estimated; the mass and the centre of mass of a point mass are, exactly."""
    point = Payload(PAYLOAD.mass, PAYLOAD.com)
    model = payload.payload_model(spec.load("stanford"))
    found = payload.estimate_payload(model, _exact_samples(trajectory, point, moving=[0]))
    assert not found.inertia_estimated and found.condition_number > payload.INERTIA_CONDITION_LIMIT
    errors = _relative_errors(found.values[:4], np.array(point.values[:4]))
    assert errors.max() < EXACT, errors
    assert found.to_dict()["payload"]["inertia"]["std"] is None
    assert found.to_dict()["estimated"] == ["mass", "com"]
    text = found.text()
    assert "inertia not estimated: the condition number" in text and "point mass" in text
    assert "ixx" not in text and f"--payload {found.option()}" in text and found.option().count(",") == 3


# -- what is refused ---------------------------------------------------------------------


def test_a_planar_arm_is_refused_naming_what_it_cannot_feel(tmp_path, capsys):
    """planar2 moves in a vertical plane: a payload's c_z has no effect on its torques."""
    out = tmp_path / "p.json"
    assert_input_error(["identify", "planar2", str(PLANAR2_LOG), "--payload-only", "--json", str(out)], capsys,
                       f"{PLANAR2_LOG}: the data do not separate the payload's cz", out)


def test_payload_only_with_physical_is_one_line(tmp_path, capsys):
    out = tmp_path / "p.json"
    assert_input_error(["identify", "planar2", str(PLANAR2_LOG), "--payload-only", "--physical", "--json", str(out)],
                       capsys, "--payload-only and --physical", out)


def test_explicit_dynamics_is_one_line(tmp_path, capsys):
    out = tmp_path / "p.json"
    assert_input_error(["identify", "egeland3", str(PLANAR2_LOG), "--payload-only", "--json", str(out)], capsys,
                       "no parameter regressor", out)


def test_too_few_samples_is_one_line(tmp_path, capsys):
    data = tmp_path / "short.csv"
    data.write_text("\n".join(PLANAR2_LOG.read_text().splitlines()[:15]) + "\n")
    out = tmp_path / "p.json"
    assert_input_error(["identify", "planar2", str(data), "--payload-only", "--json", str(out)],
                       capsys, f"{data}: too few samples", out)


@pytest.mark.parametrize("values, words", [
    ((-1.0, 0, 0, 0, 0, 0, 0, 0, 0, 0), "mass -1 kg is not positive"),
    ((1.0, 0, 0, 0, -0.01, 0.01, 0.01, 0, 0, 0), "not positive semi-definite"),
    ((1.0, 0, 0, 0, 0.01, 0.01, 0.03, 0, 0, 0), "triangle inequality"),
    ((1.0, 0, 0, 0, 0.01, 0.01, 0.0, 0, 0, 0), "not positive definite"),  # a thin rod: PSD, not PD
])
def test_physically_inconsistent_numbers_are_named(values, words):
    assert words in payload.consistency_problem(np.array(values, float), True)
    assert payload.consistency_problem(np.array(TRUE), True) is None


def test_an_inconsistent_estimate_is_not_written(trajectory):
    model = payload.payload_model(spec.load("stanford"))
    found = payload.estimate_payload(model, _exact_samples(trajectory, PAYLOAD))
    with pytest.raises(SpecError, match="not physically consistent"):
        payload.payload_spec_text(model, dataclasses.replace(found, problem="its mass is 0"), "log.csv", "note")
