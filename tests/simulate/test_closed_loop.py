"""The C closed-loop simulation against independent Python simulations and closed forms."""

from __future__ import annotations

import numpy as np
import pytest
import reference_planar2 as book
from conftest import assert_input_error
from scipy.linalg import expm

from ctgen import commands
from ctgen.simulate.closed_loop import run
from ctgen.simulate.options import SimulationOptions, from_fields

KP, KV = 100.0, 20.0
H = 1e-3
#: The C runtime and the numpy reference run the same RK4 on the same equations; they
#: differ by rounding accumulated over 5000 steps.
SAME_SCHEME = 1e-10


def _run(planar2_dir, fields: dict | None = None):
    return run(planar2_dir, "planar2", 2, from_fields(fields or {}))


def _start_on_trajectory():
    qr, dqr, _ = book.sine_reference(0.0)
    return np.concatenate([qr, dqr])


def test_csv_columns_are_the_documented_ones(planar2_dir):
    result = _run(planar2_dir, {"timing.duration": 0.01})
    assert result.columns == ("t", "q1", "q2", "dq1", "dq2", "qr1", "qr2", "e1", "e2", "tau1", "tau2")
    assert len(result.t) == 11
    np.testing.assert_allclose(result.block("e"), result.block("qr") - result.block("q"), atol=1e-15)


@pytest.mark.parametrize("timing, sample_period", [("book", None), ("continuous", None), ("sampled", 0.01)])
def test_c_simulation_matches_python_rk4(planar2_dir, timing, sample_period):
    """Example 3.4-1 over 5 s: the C loop and a numpy loop written from the book agree."""
    result = _run(planar2_dir, {"timing.mode": timing, "timing.sample_period": sample_period})
    t, x = book.closed_loop(_start_on_trajectory(), 5.0, H, timing=timing, sample_period=sample_period)
    np.testing.assert_allclose(result.t, t, atol=1e-12)
    assert np.max(np.abs(result.block("q") - x[:, :2])) < SAME_SCHEME
    assert np.max(np.abs(result.block("dq") - x[:, 2:])) < SAME_SCHEME


def _held_reference_error(t_end, h):
    """Exact solution of the loop the book simulates, with the exact model: each joint obeys
    qdd = ddqr_k + kv (dqr_k - dq) + kp (qr_k - q) with the reference held at t_k, a linear
    ODE solved step by step with the matrix exponential (no RK4, no robot model)."""
    A = np.array([[0.0, 1.0], [-KP, -KV]])
    Phi = expm(A * h)
    Gamma = np.linalg.solve(A, Phi - np.eye(2))  # integral of e^{As} ds over one step
    steps = int(round(t_end / h))
    qr0, dqr0, _ = book.sine_reference(0.0)
    states = [np.array([qr0[j], dqr0[j]]) for j in range(2)]
    errors = [np.zeros(2)]
    for k in range(steps):
        qr, dqr, ddqr = book.sine_reference(k * h)
        for j in range(2):
            forcing = np.array([0.0, ddqr[j] + KV * dqr[j] + KP * qr[j]])
            states[j] = Phi @ states[j] + Gamma @ forcing
        qr_next = book.sine_reference((k + 1) * h)[0]
        errors.append(qr_next - np.array([s[0] for s in states]))
    return np.array(errors)


def test_book_timing_error_is_what_the_reference_hold_explains(planar2_dir):
    """Exact model, start on the trajectory: the whole tracking error is the reference lag."""
    result = _run(planar2_dir, {"timing.mode": "book"})
    predicted = _held_reference_error(5.0, H)
    assert np.max(np.abs(result.block("e") - predicted)) < 1e-9
    # and its size is about half a step of lag, (h/2) max|dqr| = (h/2) 0.1 (2 pi / 2)
    lag = H / 2 * 0.1 * np.pi
    worst = np.abs(result.block("e")[result.t >= 1.0]).max()
    assert 0.95 * lag < worst < 1.05 * lag


def test_continuous_timing_tracks_to_integration_accuracy(planar2_dir):
    result = _run(planar2_dir, {"timing.mode": "continuous"})
    assert np.abs(result.block("e")).max() < 1e-10


@pytest.mark.parametrize("timing, allowance", [("continuous", 1e-9), ("book", 2e-4)])
def test_error_from_rest_decays_like_critical_damping(planar2_dir, timing, allowance):
    """From q = 0, dq = 0, e obeys e'' + 20 e' + 100 e = 0: e(t) = (e0 + (e0' + 10 e0) t) e^{-10 t},
    exactly with continuous timing, and up to the reference-hold error with the book's timing."""
    result = _run(planar2_dir, {"timing.mode": timing, "initial.q": [0.0], "initial.dq": [0.0]})
    qr0, dqr0, _ = book.sine_reference(0.0)
    t = result.t[:, None]
    predicted = (qr0 + (dqr0 + 10 * qr0) * t) * np.exp(-10 * t)
    assert np.abs(result.block("e") - predicted).max() < allowance
    assert np.abs(result.block("e")[0]).max() == pytest.approx(0.1)


def test_sampled_torque_is_held_and_error_grows_with_the_sample_period(planar2_dir):
    worst = []
    for ts in (0.002, 0.005, 0.01, 0.02):
        result = _run(planar2_dir, {"timing.mode": "sampled", "timing.sample_period": ts})
        tau = result.block("tau")
        per = int(round(ts / H))
        for k in range(0, len(tau) - per, per):
            assert np.all(tau[k:k + per] == tau[k])
        worst.append(np.abs(result.block("e")[result.t >= 1.0]).max())
    assert worst == sorted(worst)
    assert worst[-1] > 5 * worst[0]


def test_quintic_move_ends_at_rest_on_target(planar2_dir):
    result = _run(planar2_dir, {"reference.kind": "quintic", "reference.q_start": [0.0, 0.0], "reference.q_end": [0.5, -0.3], "reference.move_time": 1.0, "timing.duration": 1.5, "timing.mode": "continuous"})
    np.testing.assert_allclose(result.block("qr")[-1], [0.5, -0.3], atol=1e-15)
    np.testing.assert_allclose(result.block("q")[-1], [0.5, -0.3], atol=1e-9)
    assert np.abs(result.block("dq")[-1]).max() < 1e-9


def test_simulate_verb_writes_csv_and_plot(tmp_path, capsys):
    csv, png = tmp_path / "run.csv", tmp_path / "run.png"
    status = commands.main(["simulate", "planar2", "--wn", "10", "--duration", "1", "--csv", str(csv),
                       "--plot", str(png)])
    assert status == 0
    out = capsys.readouterr().out
    assert "worst |e|" in out and "torque range" in out
    assert csv.read_text().startswith("t,q1,q2,dq1,dq2,qr1,qr2,e1,e2,tau1,tau2\n")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_adaptive_run_logs_and_plots_its_estimate(tmp_path, capsys, monkeypatch):
    """slotine_li's CSV adds s and the adapted entries of theta_hat; its plot draws the run
    beside the same run under ct_pd and the estimate beside the plant's theta (the plotter
    receives both: the ct_pd run's error is the larger, the plant's m2 is 1.5 kg)."""
    from ctgen.simulate import plot

    seen = {}
    monkeypatch.setattr(plot, "adaptive_run", lambda result, fixed, truth, robot, path: (
        seen.update(result=result, fixed=fixed, truth=truth), path.write_bytes(b"\x89PNG\r\n\x1a\n")))
    csv, png = tmp_path / "run.csv", tmp_path / "run.png"
    argv = ["simulate", "planar2", "--controller", "slotine_li", "--plant-payload", "0.5", "--duration", "3",
            "--csv", str(csv), "--plot", str(png)]
    assert commands.main(argv) == 0
    payload_body = ",".join(f"theta_hat.{name}2" for name in ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz",
                                                              "Izz"))
    assert csv.read_text().splitlines()[0].endswith(f",tau1,tau2,s1,s2,{payload_body}")
    assert seen["fixed"].columns[-1] == "tau2" and seen["truth"]["m2"] == 1.5
    assert np.abs(seen["fixed"].block("e")).max() > 10 * np.abs(seen["result"].block("e")[1000:]).max()
    assert "payload mass estimate at the end" in capsys.readouterr().out and png.exists()


def test_wn_zeta_is_kp_kv(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert commands.main(["simulate", "planar2", "--wn", "10", "--zeta", "1", "--duration", "0.2", "--csv", str(a)]) == 0
    assert commands.main(["simulate", "planar2", "--kp", "100", "--kv", "20", "--duration", "0.2", "--csv", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize("argv, message", [
    (["--timing", "sampled", "--sample-period", "0.0015"], "sample"),
    (["--kp", "1,2,3"], "expected 1 or 2 values"),
    (["--kp", "100", "--wn", "10"], "alternatives"),
    (["--step", "-1"], "--step: every value must be > 0"),
    (["--sample-period", "0.01"], "--sample-period: only used with --timing sampled"),
])
def test_bad_simulation_options_are_one_line_exit_2(tmp_path, capsys, argv, message):
    csv = tmp_path / "x.csv"
    assert_input_error(["simulate", "planar2", *argv, "--csv", str(csv)], capsys, message, csv)


# -- the plant's own parameters (--plant-param, --plant-payload) -------------------------------

#: A run with a p input against the compiled-in run: the same equations with the numbers
#: read from p instead of folded in, so the two C programs round differently; the
#: difference stays at rounding accumulated over 5000 steps.
SAME_MODEL = 1e-12
#: Worst |e| after the transient when plant and controller agree: the book timing's
#: reference hold, (h/2) |dqr| = 1.57e-4 rad (README of runtime_c).
HELD_REFERENCE_ERROR = 2e-4


def _worst_error(result, after=1.0):
    return float(np.abs(result.block("e")[result.t >= after]).max())


def test_plant_param_equal_to_the_controllers_is_the_nominal_run():
    from ctgen import spec
    from ctgen.simulate.closed_loop import simulate_spec

    nominal = simulate_spec(spec.load("planar2"), SimulationOptions())
    same = simulate_spec(spec.load("planar2"), from_fields({"plant.params": {"m2": 1.0}}))
    assert np.max(np.abs(same.data - nominal.data)) < SAME_MODEL
    # in the one build with p, plant and controller given the same values are one run, bit for bit
    controller_side = simulate_spec(spec.load("planar2"), from_fields({"model.params": {"m2": 1.0}}))
    assert same.csv_text == controller_side.csv_text
    heavier = simulate_spec(spec.load("planar2"), from_fields({"plant.params": {"m2": 1.5}}))
    assert _worst_error(nominal) < HELD_REFERENCE_ERROR < 10 * HELD_REFERENCE_ERROR < _worst_error(heavier)


def test_a_plant_payload_at_the_tip_is_a_heavier_tip_mass():
    """planar2's link 2 is a point mass m2 at its frame's origin: a point payload there is
    physically the same arm as m2 + payload (an independent formulation of the plant)."""
    from ctgen import Payload, spec
    from ctgen.simulate.closed_loop import simulate_spec

    robot = spec.load("planar2")
    loaded = simulate_spec(robot, from_fields({"plant.payload": Payload(0.5)}))
    heavier = simulate_spec(robot, from_fields({"plant.params": {"m2": 1.5}}))
    assert np.max(np.abs(loaded.data - heavier.data)) < SAME_MODEL
    # the controller that knows the payload tracks as the nominal loop does
    known = simulate_spec(robot, from_fields({"plant.payload": Payload(0.5), "model.params": {"payload_mass": 0.5}}))
    assert _worst_error(known) < HELD_REFERENCE_ERROR < 10 * HELD_REFERENCE_ERROR < _worst_error(loaded)


@pytest.mark.parametrize("argv, message", [
    (["--plant-param", "m9=1"], "--plant-param: planar2 has no parameter 'm9' (known: m1, m2, a1, a2, g)"),
    (["--plant-param", "mc_11=1"], "model-error scales are the controller's"),
    (["--plant-param", "payload_mass=1"], "no parameter 'payload_mass'"),
    (["--plant-payload", "1,2"], "expected 1, 4 or 10 numbers"),
    (["--plant-payload", "-1"], "--plant-payload.mass: must be >= 0"),
    # a plant the spec readers would refuse: it ran (exit 0) or diverged (exit 1) before
    (["--plant-param", "m1=-5"], "with m1 = -5.0, the plant's joints[0] ('theta1').mass: must be >= 0, got -5.0"),
    (["--plant-payload", "1", "--plant-param", "payload_mass=-1"], "the plant's payload mass: must be >= 0"),
    (["--plant-payload", "1,0,0,0,1,1,1,0,0,0", "--plant-param", "payload_ixx=-5"],
     "the plant's payload inertia: is not positive semi-definite"),
    (["--plant-payload", "0", "--plant-param", "m2=0"],
     "the plant's joints[1] ('theta2').com[0]: has no finite value (its mass plus the payload's must stay > 0)"),
])
def test_bad_plant_options_are_one_line_exit_2(tmp_path, capsys, argv, message):
    csv = tmp_path / "run.csv"
    assert_input_error(["simulate", "planar2", "--csv", str(csv), *argv], capsys, message, csv)


def test_a_csv_trajectory_shorter_than_a_step_names_the_file_not_duration(tmp_path, capsys):
    # the duration defaults to the last sample's t; the message said "--duration 4e-09 s"
    path = tmp_path / "short.csv"
    path.write_text("t,qr1,qr2,dqr1,dqr2,ddqr1,ddqr2\n0,0,0,0,0,0,0\n4e-9,0,0,0,0,0,0\n")
    csv = tmp_path / "run.csv"
    assert_input_error(["simulate", "planar2", "--trajectory", "csv", "--trajectory-file", str(path), "--csv", str(csv)],
                       capsys, f"{path}: column t: the last sample's t = 4e-09 s is the run's duration, shorter than "
                               "--step 0.001 s", csv)


def _edited_ur5(tmp_path, mass: float, damping: float):
    """The UR5's URDF with the upper arm's mass changed at a constant first moment m c and
    inertia about the joint frame (what theta's m alone changes), and the elbow's viscous
    friction set: the plant of ``--plant-param upper_arm_link_m=..,elbow_joint_fv=..`` read
    by the URDF parser instead. The file's upper arm: 8.393 kg at z = 0.28 m, Ixx = Iyy =
    0.22689067591 kg m^2 about the centre."""
    from conftest import UR5, robot_data

    m0, z0, i0 = 8.393, 0.28, 0.22689067591
    z1 = m0 * z0 / mass
    i1 = i0 + m0 * z0 ** 2 - mass * z1 ** 2
    old = ('<mass value="8.393"/>\n      <origin rpy="0 0 0" xyz="0.0 0.0 0.28"/>\n      '
           '<inertia ixx="0.22689067591" ixy="0.0" ixz="0.0" iyy="0.22689067591"')
    new = (f'<mass value="{mass!r}"/>\n      <origin rpy="0 0 0" xyz="0.0 0.0 {z1!r}"/>\n      '
           f'<inertia ixx="{i1!r}" ixy="0.0" ixz="0.0" iyy="{i1!r}"')
    elbow = '<limit effort="150.0" lower="-3.14159265359" upper="3.14159265359" velocity="3.15"/>\n    '
    text = open(robot_data(UR5)).read()
    assert text.count(old) == 1 and text.count(elbow + '<dynamics damping="0.0"') == 1
    text = text.replace(old, new).replace(elbow + '<dynamics damping="0.0"', elbow + f'<dynamics damping="{damping!r}"')
    path = tmp_path / "ur5_robot.urdf"
    path.write_text(text)
    return path


def test_a_urdf_plants_inertial_parameters_are_the_edited_urdfs_plant(tmp_path):
    """``--plant-param`` with a URDF arm's theta names (ctgen.dynamics.inertial_parameters):
    the run equals the nominal controller on the plant of a URDF file edited to those
    numbers, read by the URDF parser with compiled-in numbers; and MuJoCo's plant, edited
    through its MjSpec, agrees."""
    from conftest import UR5, robot_data

    from ctgen import spec
    from ctgen.simulate import mujoco_plant
    from ctgen.simulate.closed_loop import simulate_spec

    fields = {"timing.duration": 0.5, "plant.params": {"upper_arm_link_m": 10.4, "elbow_joint_fv": 2.0}}
    ur5 = spec.load(robot_data(UR5))
    by_p = simulate_spec(ur5, from_fields(fields))
    edited = spec.load(str(_edited_ur5(tmp_path, 10.4, 2.0)))
    by_file = simulate_spec(edited, from_fields({"timing.duration": 0.5, "model.spec": ur5}))
    nominal = simulate_spec(ur5, from_fields({"timing.duration": 0.5}))
    assert np.max(np.abs(by_p.data - by_file.data)) < 1e-9 < np.max(np.abs(by_p.data - nominal.data))
    in_mujoco = mujoco_plant.simulate(ur5, from_fields(fields))
    assert np.max(np.abs(by_p.data - in_mujoco.data)) < 1e-9


def test_an_unknown_plant_param_of_a_urdf_names_its_inertial_parameters(tmp_path, capsys):
    from conftest import UR5, robot_data

    csv = tmp_path / "run.csv"
    assert_input_error(["simulate", robot_data(UR5), "--plant-param", "upper_arm_m=9", "--csv", str(csv)], capsys,
                       "or the URDF's inertial parameters shoulder_link_m, ..., wrist_3_joint_Ia (78; ctgen generate "
                       "--symbolic-params lists them)", csv)


# -- the adaptive laws (slotine_li) in the runtime's loop -------------------------------------

#: The tool the controller does not know (the identification docs' UR5 example): 2 kg, its
#: centre 5 cm out along the last body's z axis.
UNKNOWN_TOOL = (2.0, 0.0, 0.0, 0.05)
#: The noise of the identification docs (docs/identification.md), seen by the controller too.
DOCS_NOISE = {"noise.q": [1e-4], "noise.tau": [0.05], "noise.feedback": True}


@pytest.fixture(scope="module")
def excited_arms(tmp_path_factory):
    """The UR5 and the Panda with an excitation trajectory of each (``ctgen excite``'s
    optimiser, two periods of 10 s; 15 iterations, a third of its default's time, for a
    condition number within 10 % of it: 45.8 against 41.9 on the UR5) in a file:
    {name: (spec, path)}."""
    from conftest import arm_spec

    from ctgen.identify import excitation

    out = {}
    for name in ("ur5", "panda"):
        arm = arm_spec(name)
        path = tmp_path_factory.mktemp("excite") / f"{name}.csv"
        path.write_text(excitation.csv_text(excitation.optimise(arm, excitation.Settings(iterations=15)), 0.001,
                                            periods=2))
        out[name] = (arm, path)
    return out


def _tool_run(arm, path, law: str, extra: dict | None = None):
    from ctgen.simulate.closed_loop import simulate_spec
    from ctgen.spec.payload import Payload

    fields = {"law.controller": law, "plant.payload": Payload.from_values(UNKNOWN_TOOL), "reference.kind": "csv",
              "reference.file": str(path), "timing.duration": 20.0, "timing.mode": "continuous", **(extra or {})}
    return simulate_spec(arm, from_fields(fields))


def _worst_last_5_s(result) -> float:
    return float(np.abs(result.block("e")[result.t >= 15.0]).max())


@pytest.mark.parametrize("law", ["slotine_li", "adaptive_ct"])
@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_adaptive_laws_track_an_unknown_tool_twenty_times_better_than_ct_pd_and_weigh_it(excited_arms, name, law):
    """Issue 21's first check: a 2 kg tool the controller does not know, on an excitation
    trajectory; the worst |e| of the last 5 s of 20 s is below 1/20 of ct_pd's, with and
    without the identification docs' noise, and the estimate of the payload body's mass,
    less where it started, is the tool's 2 kg within 5 %; the run follows the file's
    reference (qr logged as ct_pd's)."""
    arm, path = excited_arms[name]
    fixed = _tool_run(arm, path, "ct_pd")
    for noise in ({}, DOCS_NOISE):
        adaptive = _tool_run(arm, path, law, noise)
        assert np.array_equal(adaptive.block("qr"), fixed.block("qr"))
        assert _worst_last_5_s(adaptive) < _worst_last_5_s(fixed) / 20, (name, noise)
        mass = adaptive.theta_hat(f"m{arm.nq}")
        assert abs((mass[-1] - mass[0]) - UNKNOWN_TOOL[0]) < 0.05 * UNKNOWN_TOOL[0], (name, noise, mass[-1] - mass[0])


def test_an_adaptive_run_follows_a_csv_reference(tmp_path):
    """A regression: an adaptive law's scope bits once hid the reference's, and every
    adaptive run followed the default sine whatever --trajectory said. qr logged at the
    samples of a CSV reference is the file's, for every law kind."""
    from ctgen import spec
    from ctgen.simulate.closed_loop import simulate_spec

    t = np.linspace(0.0, 1.0, 11)
    rows = np.column_stack([t, 0.2 * t, -0.1 * t, 0.2 + 0 * t, -0.1 + 0 * t, 0 * t, 0 * t])
    path = tmp_path / "ramp.csv"
    path.write_text("t,qr1,qr2,dqr1,dqr2,ddqr1,ddqr2\n" + "".join(",".join(map(repr, r.tolist())) + "\n" for r in rows))
    for law in ("ct_pd", "slotine_li", "adaptive_ct", "robust_ct"):
        fields = {"law.controller": law, "reference.kind": "csv", "reference.file": str(path), "timing.duration": 1.0}
        result = simulate_spec(spec.load("planar2"), from_fields({**fields, "robust.rho": 0.0} if law == "robust_ct"
                                                                  else fields))
        at_samples = np.isin(np.round(result.t, 9), np.round(t, 9))
        np.testing.assert_allclose(result.block("qr")[at_samples], rows[:, 1:3], rtol=0, atol=1e-15, err_msg=law)


def test_adaptive_ct_lyapunov_function_decreases_in_the_runtime_loop():
    """adaptive_ct in the C runtime's loop, continuous timing (the update fed each RK4
    stage's own acceleration): planar2 carrying 0.5 kg the controller does not know,
    every entry adapting; V = x^T P x + theta_tilde^T Gamma^-1 theta_tilde with the plant's
    theta never rises by more than the integrator's error and falls by the integral of
    |x|^2 (A^T P + P A = -I, P from scipy)."""
    from scipy.linalg import solve_continuous_lyapunov

    from ctgen import spec
    from ctgen.build.cache import cached_generation
    from ctgen.build.host import load_library
    from ctgen.simulate.closed_loop import simulate_spec
    from ctgen.spec.payload import Payload, attach

    planar2, payload = spec.load("planar2"), Payload.from_values([0.5, 0.2, 0.0, 0.0])
    gamma, kp, kv, amplitude, phase = 2.0, 25.0, 10.0, 0.3, [0.0, np.pi / 2]
    result = simulate_spec(planar2, from_fields({
        "law.controller": "adaptive_ct", "plant.payload": payload, "timing.mode": "continuous",
        "timing.duration": 4.0, "adaptation.adapt": "base", "adaptation.gamma": [gamma],
        "law.kp": [kp], "law.kv": [kv], "reference.amplitude": [amplitude], "reference.period": 2.0,
        "reference.phase": phase, "initial.q": [0.1, 0.2]}))
    loaded = attach(planar2, payload, "test", "payload")
    theta = np.asarray(load_library(cached_generation(loaded)[0], loaded.name, ("theta",)).theta(), float).ravel()
    estimate = np.column_stack([result.theta_hat(name) for name in result.adapted])
    assert estimate.shape[1] == theta.size
    P = solve_continuous_lyapunov(np.array([[0.0, 1.0], [-kp, -kv]]).T, -np.eye(2))
    # the reference's velocity in closed form: qr_i = a sin(pi t + phase_i)
    dqr = amplitude * np.pi * np.cos(np.pi * result.t[:, None] + np.asarray(phase)[None, :])
    x = np.stack([result.block("e"), dqr - result.block("dq")], axis=-1)  # (rows, joint, 2)
    tracking = np.einsum("rja,ab,rjb->r", x, P, x)
    V = tracking + np.sum((estimate - theta) ** 2, axis=1) / gamma
    rate = np.sum(x ** 2, axis=(1, 2))
    assert np.diff(V).max() < 1e-9 * V[0]
    integral = np.sum((rate[1:] + rate[:-1]) / 2 * np.diff(result.t))
    assert V[-1] - V[0] == pytest.approx(-integral, rel=1e-3)
    assert V[-1] < 0.95 * V[0]  # it did decrease (0.853 -> 0.761): the test is not about a loop at rest


def test_projection_keeps_the_estimate_inside_its_bounds():
    """``--adapt payload.mass=0:0.2`` with a 0.5 kg payload on planar2: the estimate rises to
    the bound, never beyond it, and stays there; unbounded, it goes past 0.2 kg."""
    from ctgen import spec
    from ctgen.simulate.closed_loop import simulate_spec
    from ctgen.spec.payload import Payload

    fields = {"law.controller": "slotine_li", "plant.payload": Payload(0.5), "timing.duration": 10.0}
    bounded = simulate_spec(spec.load("planar2"), from_fields({**fields, "adaptation.adapt": "payload.mass=0:0.2"}))
    free = simulate_spec(spec.load("planar2"), from_fields({**fields, "adaptation.adapt": "payload.mass"}))
    mass, unbounded = bounded.theta_hat("m2"), free.theta_hat("m2")  # planar2's m2 is 1 kg
    assert mass.min() >= 1.0 and mass.max() == 1.0 + 0.2 and mass[-1] == 1.0 + 0.2
    assert unbounded.max() > 1.3


def test_slotine_li_lyapunov_function_decreases_at_the_rate_kd_gives():
    """Slotine and Li's V = s^T M s / 2 + theta_tilde^T Gamma^-1 theta_tilde / 2, with the
    plant's own M and theta (planar2 carrying 0.5 kg the controller does not know, every
    parameter adapting, noiseless continuous timing): V never rises by more than the
    integrator's error, and V(end) - V(0) is -integral of s^T Kd s dt."""
    from ctgen import spec
    from ctgen.build.cache import cached_generation
    from ctgen.build.host import load_library
    from ctgen.simulate.closed_loop import simulate_spec
    from ctgen.spec.payload import Payload, attach

    planar2, payload = spec.load("planar2"), Payload.from_values([0.5, 0.2, 0.0, 0.0])
    gamma, kd = 2.0, [3.0, 1.0]
    result = simulate_spec(planar2, from_fields({
        "law.controller": "slotine_li", "plant.payload": payload, "timing.mode": "continuous",
        "timing.duration": 4.0, "adaptation.adapt": "base", "adaptation.gamma": [gamma], "adaptation.kd": kd}))
    loaded = attach(planar2, payload, "test", "payload")
    plant = load_library(cached_generation(loaded)[0], loaded.name, ("M", "theta"))
    theta = np.asarray(plant.theta(), float).ravel()
    names = result.adapted
    assert len(names) == theta.size
    estimate = np.column_stack([result.theta_hat(name) for name in names])
    s, q = result.block("s"), result.block("q")
    kinetic = np.array([si @ np.asarray(plant.M(qi)).reshape(2, 2) @ si / 2 for si, qi in zip(s, q)])
    V = kinetic + np.sum((estimate - theta) ** 2, axis=1) / (2 * gamma)
    dissipated = np.sum(np.asarray(kd) * s ** 2, axis=1)
    assert np.diff(V).max() < 1e-9 * V[0]
    integral = np.sum((dissipated[1:] + dissipated[:-1]) / 2 * np.diff(result.t))
    assert V[-1] - V[0] == pytest.approx(-integral, rel=1e-3)
    assert V[-1] < 0.8 * V[0]  # it did decrease: the test is not about a loop at rest
