"""Identification round trip: a UR5 plant carrying a payload the spec does not know,
simulated by Pinocchio (an independent rigid-body implementation) on an excitation
trajectory, torques with seeded noise; ``ctgen identify`` finds the plant's base
parameters within 3 standard deviations. Bad input gets one line and exit 2."""

from __future__ import annotations

import json
import os
import tomllib

import numpy as np
import pytest
from conftest import REPO, UR5, assert_input_error, robot_data

from ctgen import commands, spec
from ctgen.dynamics.base_parameters import base_parameters
from ctgen.dynamics.chain import chain_from_spec
from ctgen.dynamics.regressor import standard_values
from ctgen.identify import excitation, identification
from ctgen.verify import pinocchio_reference

STEP = 0.002  # s, the logging step
TORQUE_NOISE = 0.05  # N m, standard deviation of the seeded noise on every logged torque
PAYLOAD = (1.5, np.array([0.0, 0.02, 0.06]))  # kg, m in the last body's (joint) frame
VISCOUS = 0.3  # N m s/rad on every joint of the plant (the spec has none)
#: The identified base parameters must lie within this many standard deviations.
SIGMAS = 3.0


def _plant(robot):
    """Pinocchio's UR5 with the payload on the last body, and the plant's standard parameters."""
    ref = pinocchio_reference.reference_for(pinocchio_reference.without_friction(robot))
    pin = ref.pin
    last = ref.model.njoints - 1
    ref.model.inertias[last] = ref.model.inertias[last] + pin.Inertia(PAYLOAD[0], PAYLOAD[1], np.eye(3) * 1e-3)
    ref.data = ref.model.createData()
    theta = standard_values(chain_from_spec(robot), robot.parameter_values)
    n = robot.nq
    for i in range(n):  # the plant's body parameters, read back from Pinocchio itself
        theta[10 * i:10 * i + 10] = ref.model.inertias[i + 1].toDynamicParameters()
    theta[10 * n::3] = VISCOUS
    return ref, theta


def _log(path, ref, trajectory, seconds, seed, velocities=True):
    t = np.arange(round(seconds / STEP)) * STEP
    q, dq, ddq = trajectory.sample(t)
    tau = np.array([ref.id(*x) for x in zip(q, dq, ddq)]) + VISCOUS * dq
    tau += np.random.default_rng(seed).normal(scale=TORQUE_NOISE, size=tau.shape)
    n = q.shape[1]
    columns = [t[:, None], q, *([dq] if velocities else []), tau]
    names = ["t", *(f"q{i + 1}" for i in range(n)), *((f"dq{i + 1}" for i in range(n)) if velocities else ()),
             *(f"tau{i + 1}" for i in range(n))]
    np.savetxt(path, np.hstack(columns), delimiter=",", header=",".join(names), comments="")
    return path


@pytest.fixture(scope="module")
def ur5():
    robot = spec.load(robot_data(UR5))
    trajectory = excitation.optimise(robot, excitation.Settings(iterations=8))
    ref, theta = _plant(robot)
    base = base_parameters(chain_from_spec(robot), robot.parameter_values)
    true_beta = base.projection(robot.parameter_values) @ theta
    return robot, trajectory, ref, true_beta


@pytest.fixture(scope="module")
def logs(ur5, tmp_path_factory):
    _, trajectory, ref, _ = ur5
    folder = tmp_path_factory.mktemp("logs")
    return {"data": _log(folder / "data.csv", ref, trajectory, 20.0, seed=1),
            "validate": _log(folder / "validate.csv", ref, trajectory, 10.0, seed=2),
            "no_dq": _log(folder / "no_dq.csv", ref, trajectory, 20.0, seed=3, velocities=False)}


def _identified(path, tmp_path, *extra):
    out = tmp_path / "id.json"
    assert commands.main(["identify", robot_data(UR5), str(path), "--json", str(out), *extra]) == 0
    return json.loads(out.read_text())


def test_identified_base_parameters_lie_within_three_std_of_the_plants(ur5, logs, tmp_path, capsys):
    _, _, _, true_beta = ur5
    result = _identified(logs["data"], tmp_path, "--validate", str(logs["validate"]))
    values = np.array([p["value"] for p in result["base_parameters"]])
    std = np.array([p["std"] for p in result["base_parameters"]])
    errors = np.abs(values - true_beta) / std
    assert errors.max() < SIGMAS, dict(zip([p["name"] for p in result["base_parameters"]], errors))
    # the residual is the noise: no model error is left
    assert np.allclose(result["residual_rms"], TORQUE_NOISE, rtol=0.05)
    assert np.allclose(result["validation_residual_rms"], TORQUE_NOISE, rtol=0.1)
    assert result["samples"] > 9000 and result["condition_number"] > 1
    assert {"name", "expression", "value", "std"} <= result["base_parameters"][0].keys()
    assert "base parameters, condition number" in capsys.readouterr().out


def test_velocities_estimated_from_positions(ur5, logs, tmp_path):
    """Without dq columns, dq and ddq come from the filtered derivative of q."""
    _, _, _, true_beta = ur5
    result = _identified(logs["no_dq"], tmp_path)
    values = np.array([p["value"] for p in result["base_parameters"]])
    std = np.array([p["std"] for p in result["base_parameters"]])
    assert (np.abs(values - true_beta) / std).max() < SIGMAS


def test_physical_set_is_consistent_and_a_spec(ur5, logs, tmp_path):
    robot, _, _, true_beta = ur5
    out = tmp_path / "identified.toml"
    result = _identified(logs["data"], tmp_path, "-o", str(out))
    assert np.allclose(result["physical"]["residual_rms"], TORQUE_NOISE, rtol=0.1)
    tomllib.loads(out.read_text())
    identified = spec.load(str(out))  # a spec ctgen takes: masses >= 0, inertias physical
    assert identified.nq == robot.nq
    theta = standard_values(chain_from_spec(identified), identified.parameter_values)
    for i in range(robot.nq):
        mass, h = theta[10 * i], theta[10 * i + 1:10 * i + 4]
        inertia = np.array([[theta[10 * i + 4], theta[10 * i + 5], theta[10 * i + 7]],
                            [theta[10 * i + 5], theta[10 * i + 6], theta[10 * i + 8]],
                            [theta[10 * i + 7], theta[10 * i + 8], theta[10 * i + 9]]])
        pseudo = np.block([[0.5 * np.trace(inertia) * np.eye(3) - inertia, h[:, None]], [h[None, :], np.array([[mass]])]])
        assert np.linalg.eigvalsh(pseudo).min() > -1e-9
    # same kinematics, so the same base parameters; they explain the data as well as beta
    base = base_parameters(chain_from_spec(robot), robot.parameter_values)
    beta = base.projection(robot.parameter_values) @ theta
    std = np.array([p["std"] for p in result["base_parameters"]])
    assert (np.abs(beta - true_beta) / std).max() < SIGMAS


def test_a_joint_that_never_moves_is_named(ur5, tmp_path, capsys):
    """Joint 6 held still: its parameters are not excited, and identify says which."""
    _, trajectory, ref, _ = ur5
    still = excitation.Excitation(trajectory.a.copy(), trajectory.b.copy(), trajectory.q0, trajectory.period,
                                  0.0, 0.0)
    still.a[5] = 0
    still.b[5] = 0
    data = _log(tmp_path / "still.csv", ref, still, 4.0, seed=4)
    assert_input_error(["identify", robot_data(UR5), str(data)], capsys, "do not excite", tmp_path / "none")


@pytest.mark.parametrize("edit, message", [
    (lambda lines: [lines[0].replace("tau3", "torque3")] + lines[1:],
     "line 1: missing column 'tau3' (the data needs t, q1..q6, tau1..tau6; dq1..dq6 optional)"),
    (lambda lines: lines[:5] + [lines[5].replace(lines[5].split(",")[2], "nan", 1)] + lines[6:],
     "line 6, column q2: must be a finite number"),
    (lambda lines: lines[:5] + [lines[5].replace(lines[5].split(",")[2], "x1", 1)] + lines[6:],
     "line 6, column q2: not a number: 'x1'"),
    (lambda lines: lines[:10], "too few samples"),
])
def test_bad_data_is_one_line(ur5, logs, tmp_path, capsys, edit, message):
    lines = logs["validate"].read_text().splitlines()
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(edit(lines)) + "\n")
    out = tmp_path / "out.json"
    assert_input_error(["identify", robot_data(UR5), str(bad), "--json", str(out)], capsys, message, out)


def test_identify_of_explicit_dynamics_is_one_line(logs, tmp_path, capsys):
    assert_input_error(["identify", "egeland3", str(logs["validate"])], capsys, "no parameter regressor",
                       tmp_path / "none")


def test_header_names_never_become_code(tmp_path):
    """Extra columns with hostile names are ignored; only exact matches are read."""
    rows = ["t,q1,q2,tau1,tau2,__import__('os').system('false')"]
    rows += [f"{k * 0.01},0,0,0,0,1" for k in range(30)]
    path = tmp_path / "hostile.csv"
    path.write_text("\n".join(rows) + "\n")
    t, columns = identification.read_csv(path, 2)
    assert t.size == 30 and set(columns) == {"q", "tau"}


def test_written_spec_has_the_same_kinematics(ur5, logs, tmp_path):
    """The URDF's merged joint transforms become origin xyz/rpy rows: the regressor of the
    written spec is the original's (gimbal-locked rpy included: the UR5 has pitch pi/2)."""
    from ctgen.dynamics.base_parameters import numeric_regressor

    robot = ur5[0]
    out = tmp_path / "identified.toml"
    _identified(logs["validate"], tmp_path, "-o", str(out))
    written = spec.load(str(out))
    original = numeric_regressor(chain_from_spec(robot), robot.parameter_values)
    again = numeric_regressor(chain_from_spec(written), written.parameter_values)
    rng = np.random.default_rng(5)
    for _ in range(10):
        state = [rng.uniform(-3, 3, 6), rng.normal(size=6), rng.normal(size=6)]
        assert np.allclose(np.array(again(*state)), np.array(original(*state)), atol=1e-12)


PLANAR2_LOG = REPO / "docs" / "examples" / "planar2_log.csv"


def test_a_data_files_name_cannot_write_toml(tmp_path):
    """The data file's name goes into the written spec's first comment: a newline in it
    wrote a payload line into the spec (issue 23); now it stays in the comment."""
    data = tmp_path / "log\npayload = { mass = 50.0 }\n[parameters]\n#.csv"
    data.write_bytes(PLANAR2_LOG.read_bytes())
    out = tmp_path / "identified.toml"
    assert commands.main(["identify", "planar2", str(data), "-o", str(out)]) == 0
    text = out.read_text()
    assert "payload" not in tomllib.loads(text) and "parameters" not in tomllib.loads(text)
    assert text.splitlines()[0].endswith("log\\x0apayload = { mass = 50.0 }\\x0a[parameters]\\x0a#.csv")
    assert spec.load(str(out)).payload is None


@pytest.mark.parametrize("option", ["--json", "-o"])
def test_an_output_over_the_data_is_refused(tmp_path, capsys, option):
    """``identify D.csv --json D.csv`` replaced its input and exited 0; now one line, the
    data kept byte for byte (through another spelling of the path too)."""
    data = tmp_path / "log.toml" if option == "-o" else tmp_path / "log.csv"
    data.write_bytes(PLANAR2_LOG.read_bytes())
    other_spelling = str(tmp_path / "." / data.name)
    try:
        status = commands.main(["identify", "planar2", str(data), option, other_spelling])
    except SystemExit as exc:
        status = exc.code
    assert status == 2 and "is the input DATA.csv" in capsys.readouterr().err
    assert data.read_bytes() == PLANAR2_LOG.read_bytes()


def test_a_fifo_and_a_device_are_one_line_not_a_hang(tmp_path, capsys):
    """A FIFO without a writer blocked in open() for ever; /dev/zero ended in a
    MemoryError traceback: both go through the bounded reader now."""
    fifo = tmp_path / "data.csv"
    os.mkfifo(fifo)
    assert_input_error(["identify", "planar2", str(fifo)], capsys, f"{fifo}: empty file", tmp_path / "none")
    assert_input_error(["identify", "planar2", "/dev/zero"], capsys, "not a regular file or a pipe",
                       tmp_path / "none")
    assert_input_error(["identify", "planar2", str(PLANAR2_LOG), "--validate", "/dev/zero"], capsys,
                       "not a regular file or a pipe", tmp_path / "none")


def _planar2_log_edited(path, edit) -> str:
    """docs/examples/planar2_log.csv (t, q1, q2, dq1, dq2, tau1, tau2 every 10 ms) with
    ``edit(rows)`` applied to its rows, each a list of fields, the header first."""
    rows = [line.split(",") for line in PLANAR2_LOG.read_text().splitlines()]
    path.write_text("".join(",".join(row) + "\n" for row in edit(rows)))
    return str(path)


def _bogus_tau1_first(rows):
    """A second tau1 column, of zeros, before the logged one: the first of two was read (residual 38.9 N m)."""
    return [row[:5] + (["tau1"] if k == 0 else ["0"]) + row[5:] for k, row in enumerate(rows)]


def _underscored(rows):
    """1_000 as line 3's tau1: float() reads 1000."""
    rows[2][5] = "1_000"
    return rows


def _times_apart(step):
    def edit(rows):
        for k, row in enumerate(rows[1:]):
            row[0] = repr(k * step)
        return rows
    return edit


def _long_header(rows):
    """A header line of 20 MB: it became a csv field-limit traceback."""
    rows[0].append("x" * 20_000_000)
    return [rows[0]] + [row + ["0"] for row in rows[1:]]


@pytest.mark.parametrize("edit, message", [
    (_bogus_tau1_first, "line 1, column 7: column 'tau1' appears twice (also column 6)"),
    (_underscored, "line 3, column tau1: not a number: '1_000'"),
    # LinAlgError in filtfilt, and scipy's butter refusing a cut-off of 0
    (_times_apart(1e-300), "t: the samples are 1e-300 s apart; at least 1e-06 s"),
    (_times_apart(5e-324), "t: the samples are 4.94e-324 s apart; at least 1e-06 s"),
    # 20 kHz with the default 5 Hz cut-off: the filter's coefficients lose the positions
    (_times_apart(5e-5), "--cutoff: 5 Hz is below 0.001 of the Nyquist frequency 10000 Hz"),
    (_long_header, "line 1: the header row is longer than 100000 bytes"),
])
def test_bad_identification_data_is_one_line_naming_the_file(tmp_path, capsys, edit, message):
    """Data ``identify`` took silently (a second tau1, 1_000) or with a traceback (samples
    1e-300 s apart, a 20 MB header) in issue 23: exit 2, one line naming the file."""
    data = _planar2_log_edited(tmp_path / "data.csv", edit)
    out = tmp_path / "id.json"
    assert_input_error(["identify", "planar2", data, "--json", str(out)], capsys, f"{data}: {message}", out)
