"""Simulate, MuJoCo plant: the generated controller with MuJoCo's physics as the plant, against
the C runtime's own closed loop, and MuJoCo's M and N of URDF arms against the generated ones.

MuJoCo is an implementation of rigid-body dynamics and RK4 that no one here wrote; with the
same integrator and step, the two closed loops may differ only by rounding.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
from conftest import PANDA, UR5, assert_input_error, robot_data

from ctgen import commands, spec
from ctgen.common.errors import SimulationError, SpecError
from ctgen.common.verification import EXACT_TOLERANCE
from ctgen.simulate.closed_loop import simulate_spec, summary
from ctgen.verify import validate

pytest.importorskip("mujoco")
from ctgen.simulate import mujoco_plant
from ctgen.simulate.options import SimulationOptions, from_fields

#: The two plants run the same RK4 on the same dynamics in a different order of
#: operations: rounding (1e-16 per step) accumulated over a few thousand steps of a stable
#: loop stays far below this (measured: 3e-16 on planar2, 1e-14 with saturation).
SAME_LOOP = 1e-9
#: A controller 30 % wrong about link 2's mass tracks a hundred times worse than the right one.
WRONG_MODEL_GROWTH = 100.0


def _panda():
    return spec.load(robot_data(PANDA), selection=spec.ChainSelection(tip="panda_hand", friction=False))


@pytest.fixture(scope="module")
def panda():
    return _panda()


def _agreement(robot, options: SimulationOptions) -> tuple[float, np.ndarray, np.ndarray]:
    """Worst difference of the tracking errors (and of the positions, which move by the
    whole trajectory) of the two plants over the run, rad; and both runs' errors."""
    runtime = simulate_spec(robot, options)
    mujoco = mujoco_plant.simulate(robot, options)
    assert mujoco.columns == runtime.columns
    np.testing.assert_array_equal(mujoco.t, runtime.t)
    worst = max(np.abs(mujoco.block(name) - runtime.block(name)).max() for name in ("e", "q"))
    return float(worst), runtime.block("e"), mujoco.block("e")


@pytest.mark.parametrize("settings", [
    {}, {"timing.mode": "continuous", "law.controller": "ct_pid", "initial.q": [0.05, -0.05]},
    {"timing.mode": "sampled", "timing.sample_period": 0.005, "law.controller": "ct_pid"},
    {"timing.mode": "continuous", "law.controller": "pid_joint", "law.tau_max": [30.0, 10.0],
     "disturbance.constant": [0.5], "disturbance.amplitude": [1.0], "disturbance.period": 0.3},
    {"reference.kind": "quintic", "law.controller": "ct_approx", "initial.q": [0.0], "initial.dq": [0.0]},
], ids=["book", "continuous-pid", "sampled-pid", "saturated-disturbed", "quintic"])
def test_example_3_4_1_in_mujoco_is_the_runtime_loop(planar2_spec, settings):
    worst, runtime, _ = _agreement(planar2_spec, from_fields(settings))
    assert worst < SAME_LOOP and np.abs(runtime).max() > 1e-6, worst


def test_damping_and_armature_are_the_same_in_both_plants():
    text = spec.builtin_text("planar2").decode().replace('mass = "m2"', 'mass = "m2"\nviscous = 0.4\narmature = 0.2')
    robot = spec.toml.parse(text.encode(), "damped.toml", None, "damped.toml")
    worst, _, _ = _agreement(robot, from_fields({"law.controller": "pd_gravity"}))
    assert worst < SAME_LOOP, worst


def test_a_wrong_controller_model_grows_the_same_error_in_both_plants(planar2_spec):
    nominal, _, _ = _agreement(planar2_spec, from_fields({"timing.duration": 3.0}))
    worst, _, mujoco = _agreement(planar2_spec, from_fields({"timing.duration": 3.0, "model.params": {"m2": 1.3}}))
    right = simulate_spec(planar2_spec, from_fields({"timing.duration": 3.0})).block("e")
    assert worst < SAME_LOOP and nominal < SAME_LOOP, (worst, nominal)
    assert np.abs(mujoco[1000:]).max() > WRONG_MODEL_GROWTH * np.abs(right[1000:]).max()


def test_another_integrator_is_another_loop(planar2_spec):
    """--mujoco-integrator euler runs MuJoCo's semi-implicit Euler: the arm still tracks,
    but the loop is no longer the runtime's RK4."""
    options = from_fields({"timing.duration": 2.0})
    runtime = simulate_spec(planar2_spec, options).block("e")
    euler = mujoco_plant.simulate(planar2_spec, options, "euler").block("e")
    assert SAME_LOOP < np.abs(euler - runtime).max() < 1e-3


def test_divergence_is_reported_in_the_runtimes_words(planar2_spec, capsys):
    """RK4 at h = 10 ms cannot integrate a 1e4 rad/s loop: the errors explode (the
    runtime's grow past 1e30 rad). MuJoCo calls |qacc| > 1e10 divergence, resets its
    state and warns; that is one line and exit status 1, as the runtime's divergence is."""
    options = from_fields({"law.kp": [1e8], "law.kv": [2e4], "timing.step": 0.01, "timing.duration": 3.0})
    assert np.abs(simulate_spec(planar2_spec, options).block("e")).max() > 1e30
    with pytest.raises(SimulationError, match="diverged: the state became non-finite in the step from t = "):
        mujoco_plant.simulate(planar2_spec, options)
    assert commands.main(["simulate", "planar2", "--plant", "mujoco", "--kp", "1e8", "--kv", "2e4",
                          "--step", "0.01", "--duration", "3"]) == 1
    assert len(capsys.readouterr().err.splitlines()) == 1


def test_the_command_prints_the_runtime_summary_with_the_plant_named(planar2_spec, tmp_path, capsys):
    assert commands.main(["simulate", "planar2", "--plant", "mujoco", "--duration", "2",
                          "--csv", str(tmp_path / "m.csv")]) == 0
    out = capsys.readouterr().out.splitlines()
    options = from_fields({"timing.duration": 2.0})
    expected = summary(planar2_spec, simulate_spec(planar2_spec, options), options).splitlines()
    assert out[0] == expected[0] + f", plant MuJoCo {sys.modules['mujoco'].__version__} rk4"
    assert out[1:3] == expected[1:3]
    assert (tmp_path / "m.csv").read_text().splitlines()[0] == "t,q1,q2,dq1,dq2,qr1,qr2,e1,e2,tau1,tau2"


def test_without_mujoco_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco raises ImportError
    assert_input_error(["simulate", "planar2", "--plant", "mujoco", "--csv", str(tmp_path / "m.csv")], capsys,
                       "pip install 'ctgen[mujoco]'", tmp_path / "m.csv")


def test_the_integrator_option_needs_the_mujoco_plant(tmp_path, capsys):
    assert_input_error(["simulate", "planar2", "--mujoco-integrator", "euler", "--csv", str(tmp_path / "m.csv")],
                       capsys, "needs --plant mujoco", tmp_path / "m.csv")


def _worst_terms(robot) -> tuple[float, float]:
    report = validate.validate_against_mujoco(robot, samples=50, seed=2)
    assert report.passed, report.table()
    worst = {c.quantity: c.worst for c in report.checks}
    return worst["M"], worst["N"]


def test_ur5_from_its_urdf_agrees_with_mujoco():
    worst = _worst_terms(spec.load(robot_data(UR5), selection=spec.ChainSelection(friction=False)))
    assert max(worst) < EXACT_TOLERANCE, worst


def test_a_rotated_base_turns_gravity_into_mujocos_world():
    """--base upper_arm_link: the UR5's upper arm is pitched 90 deg in the URDF's root, so
    ctgen's gravity (-z of the base link) is another direction in MuJoCo's world."""
    robot = spec.load(robot_data(UR5), selection=spec.ChainSelection(base="upper_arm_link", friction=False))
    gravity = mujoco_plant.mujoco_arm(robot, 1e-3).model.opt.gravity
    assert abs(gravity[2]) < 9.0  # not the root's -z
    worst = _worst_terms(robot)
    assert max(worst) < EXACT_TOLERANCE, worst


@pytest.mark.slow
def test_panda_from_its_urdf_agrees_with_mujoco(panda):
    worst = _worst_terms(panda)
    assert max(worst) < EXACT_TOLERANCE, worst


@pytest.mark.slow
def test_panda_trajectory_in_mujoco_is_the_runtime_loop(panda):
    worst, runtime, _ = _agreement(panda, SimulationOptions())
    assert worst < SAME_LOOP and np.abs(runtime).max() > 1e-6, worst


def test_a_plant_payload_the_controller_does_not_know_is_the_same_plant_in_both(planar2_spec):
    # the exported MJCF takes the plant's parameters (the payload merged into link 2)
    from ctgen.spec.payload import Payload
    options = from_fields({"plant.payload": Payload.from_values([0.5, 0.1, 0.0, 0.0]), "timing.duration": 2.0})
    worst, runtime, _ = _agreement(planar2_spec, options)
    assert worst < SAME_LOOP
    nominal = simulate_spec(planar2_spec, from_fields({"timing.duration": 2.0})).block("e")
    assert np.abs(runtime).max() > WRONG_MODEL_GROWTH * np.abs(nominal[len(nominal) // 2:]).max()


def test_a_urdf_payload_is_a_body_in_mujoco():
    # a URDF reaches MuJoCo through its own parser: the payload is a welded body there
    from ctgen.spec.payload import Payload
    robot = spec.load(robot_data(UR5), selection=spec.ChainSelection(friction=False))
    options = from_fields({"plant.payload": Payload.from_values([2.0, 0.0, 0.0, 0.05]), "timing.duration": 1.0})
    worst, runtime, _ = _agreement(robot, options)
    assert worst < SAME_LOOP
    assert np.abs(runtime).max() > 1e-3  # the unknown payload is felt


ROD_ARM_URDF = """<robot name="rod_arm">
  <link name="base"/>
  <link name="ctgen_payload"><inertial><mass value="1"/><origin xyz="0.5 0 0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="ctgen_payload"/><axis xyz="0 1 0"/>
    <origin xyz="0 0 1"/></joint>
</robot>
"""


def test_a_urdf_payload_may_be_a_thin_rod_on_a_link_of_any_name(tmp_path):
    # a link named as ctgen once named the payload's body (MuJoCo refused the repeated name:
    # a traceback), and a rod along x (a zero principal moment: MuJoCo refused the inertia,
    # where the chain route gives every body the floor ctgen.codegen.mjcf.MIN_INERTIA)
    from ctgen.spec.payload import Payload
    path = tmp_path / "rod_arm.urdf"
    path.write_text(ROD_ARM_URDF)
    robot = spec.load(str(path))
    rod = Payload.from_values([1.0, 0.2, 0.0, 0.0, 0.0, 0.01, 0.01, 0.0, 0.0, 0.0])
    options = from_fields({"plant.payload": rod, "timing.duration": 0.5})
    worst, runtime, _ = _agreement(robot, options)
    assert worst < SAME_LOOP
    assert np.abs(runtime).max() > 1e-3  # the unknown payload is felt


def _reference_csv(path, duration: float = 1.0, h: float = 0.01) -> str:
    """Samples t, qr, dqr, ddqr of a two-joint cosine move (written out by hand)."""
    t = np.arange(0.0, duration + h / 2, h)
    w = 2 * np.pi / duration
    rows = [[tk, 0.2 * np.cos(w * tk), -0.1 * np.cos(w * tk), -0.2 * w * np.sin(w * tk), 0.1 * w * np.sin(w * tk),
             -0.2 * w * w * np.cos(w * tk), 0.1 * w * w * np.cos(w * tk)] for tk in t]
    path.write_text("t,qr1,qr2,dqr1,dqr2,ddqr1,ddqr2\n" + "".join(",".join(repr(float(v)) for v in r) + "\n" for r in rows))
    return str(path)


def test_a_csv_reference_is_the_same_loop_in_both_plants(planar2_spec, tmp_path):
    """Every option of the runtime works with MuJoCo as the plant: the loop is the runtime's
    (before, the Python copy of the loop refused CSV references)."""
    options = from_fields({"reference.kind": "csv", "reference.file": _reference_csv(tmp_path / "ref.csv")})
    worst, runtime, _ = _agreement(planar2_spec, options)
    assert worst < SAME_LOOP and np.abs(runtime).max() > 1e-6, worst


def test_noise_and_noisy_feedback_are_the_same_in_both_plants(planar2_spec):
    options = from_fields({"noise.q": [1e-3], "noise.dq": [1e-2], "noise.feedback": True, "noise.seed": 7, "timing.duration": 2.0})
    worst, runtime, _ = _agreement(planar2_spec, options)
    assert worst < SAME_LOOP and np.abs(runtime).max() > 1e-4, worst


def test_a_task_space_run_is_the_same_in_both_plants(planar2_spec):
    options = from_fields({"law.controller": "ct_task", "reference.task": "line", "timing.duration": 1.5, "timing.mode": "continuous"})
    runtime = simulate_spec(planar2_spec, options)
    mujoco = mujoco_plant.simulate(planar2_spec, options)
    assert mujoco.columns == runtime.columns and "ex1" in runtime.columns
    worst = max(np.abs(mujoco.block(name) - runtime.block(name)).max() for name in ("q", "x", "ex"))
    assert worst < SAME_LOOP, worst


def test_a_controller_spec_is_the_same_in_both_plants(planar2_spec, tmp_path):
    """--controller-spec: the controller believes link 2 is 30 % heavier; both plants are
    the simulated spec's arm, and both logs show the same (large) error."""
    wrong = tmp_path / "heavy.toml"
    wrong.write_text(spec.builtin_text("planar2").decode().replace("m2 = 1.0", "m2 = 1.3"))
    options = from_fields({"model.spec": spec.load(str(wrong)), "timing.duration": 2.0})
    worst, runtime, _ = _agreement(planar2_spec, options)
    nominal = simulate_spec(planar2_spec, from_fields({"timing.duration": 2.0})).block("e")
    assert worst < SAME_LOOP, worst
    assert np.abs(runtime[1000:]).max() > WRONG_MODEL_GROWTH * np.abs(nominal[1000:]).max()


def test_a_joint_mujoco_cannot_name_is_refused(planar2_spec, monkeypatch):
    """A joint MuJoCo's model does not have by its name (U+FFFE was accepted, looked up as
    -1, and the last joint driven instead) is one line naming the joint."""
    original = mujoco_plant.mujoco_module().mj_name2id
    monkeypatch.setattr(mujoco_plant.mujoco_module(), "mj_name2id",
                        lambda model, kind, name: -1 if name == "theta1" else original(model, kind, name))
    with pytest.raises(SpecError, match="theta1"):
        mujoco_plant.simulate(planar2_spec, from_fields({"timing.duration": 0.01}))
