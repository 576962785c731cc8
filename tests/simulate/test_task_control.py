"""The task-space laws ct_task and osc (ctgen.codegen.laws, space "task") and their closed
loop in the C runtime (runtime_c/task_trajectory.c): the commanded task acceleration
against Pinocchio's forward dynamics and frame acceleration, the null space, damping at
the UR5's wrist singularity, and the task error against the closed-form solution of
e'' + kv e' + kp e = 0.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PANDA, UR5, assert_input_error, robot_data
from scipy.spatial.transform import Rotation

from ctgen import commands, spec
from ctgen.codegen import kinematics, laws, pipeline
from ctgen.simulate import closed_loop
from ctgen.simulate.options import from_fields
from ctgen.verify import pinocchio_reference

#: The laws and Pinocchio's aba/frame acceleration are independent double-precision
#: computations through M^-1 and (J M^-1 J^T)^-1: rounding times their condition
#: numbers (1e3..1e5 at random poses) on O(10..100) accelerations.
TASK_ACCELERATION = 1e-8
#: The C loop integrates with RK4 at h = 1 ms, continuous timing: the error of the
#: integration of a mode e^{-10 t} over 1 s is (h/10)^4-ish relative, and the reference's
#: own quintic adds nothing (the law cancels it exactly); 1e-9 m on errors of 1e-2 m.
CLOSED_LOOP = 1e-9


def _functions(robot):
    model = pipeline.symbolic_model(pinocchio_reference.without_friction(robot))
    return model, {c.name: laws.law_function(model, laws.law(c.name)).function for c in laws.CONTROL_LAWS
                   if c.space == "task"}


@pytest.fixture(scope="module", params=["panda", "ur5"])
def arm(request):
    robot = (spec.load(robot_data(PANDA), selection=spec.ChainSelection(tip="panda_hand"))
             if request.param == "panda" else spec.load(robot_data(UR5)))
    model, functions = _functions(robot)
    return robot, model, functions, pinocchio_reference.reference_for(robot)


def _inputs(rng, robot, reference, q):
    n = robot.nq
    p, R, _, _ = reference.frame(robot.tip_frame, q, np.zeros(n))
    pr = p + rng.uniform(-0.05, 0.05, 3)
    Rr = Rotation.from_rotvec(rng.uniform(-0.3, 0.3, 3)).as_matrix() @ R
    return dict(pr=pr, Rr=Rr, dxr=rng.uniform(-0.5, 0.5, 6), ddxr=rng.uniform(-2, 2, 6),
                qr=rng.uniform(-1, 1, n), kp=rng.uniform(50, 150, 6), kv=rng.uniform(10, 30, 6),
                kp_null=rng.uniform(5, 40, n), kv_null=rng.uniform(2, 10, n))


def _call(function, q, dq, x, damping=0.0):
    return np.array(function(q, dq, x["pr"], x["Rr"], x["dxr"], x["ddxr"], x["qr"], x["kp"], x["kv"],
                             x["kp_null"], x["kv_null"], damping)).ravel()


@pytest.mark.parametrize("law", ["ct_task", "osc"])
def test_the_arm_accelerates_the_tip_as_commanded(arm, law):
    """With the exact model and lambda = 0, J ddq + J' dq (Pinocchio: aba, getFrameJacobian,
    getFrameClassicalAcceleration) is ddxr + Kv (dxr - J dq) + Kp e_x, e_x = [pr - p; the
    rotation vector of Rr R^T (scipy)], whatever the posture term asks."""
    robot, _, functions, reference = arm
    rng = np.random.default_rng(21)
    for _ in range(20):
        q, dq = rng.uniform(-2, 2, robot.nq), rng.uniform(-1, 1, robot.nq)
        x = _inputs(rng, robot, reference, q)
        tau = _call(functions[law], q, dq, x)
        ddq = reference.fd(q, dq, tau)
        p, R, J, drift = reference.frame(robot.tip_frame, q, dq)
        error = np.concatenate([x["pr"] - p, Rotation.from_matrix(x["Rr"] @ R.T).as_rotvec()])
        commanded = x["ddxr"] + x["kv"] * (x["dxr"] - J @ dq) + x["kp"] * error
        achieved = J @ ddq + drift
        assert np.abs(achieved - commanded).max() / np.abs(commanded).max() < TASK_ACCELERATION


def test_the_posture_term_stays_in_the_null_space():
    """Panda (7 joints, 6 task rows): changing the posture changes ddq only along the null
    space of J, and the law with kp_null = kv_null = 0 tracks the same task."""
    robot = spec.load(robot_data(PANDA), selection=spec.ChainSelection(tip="panda_hand"))
    _, functions = _functions(robot)
    reference = pinocchio_reference.reference_for(robot)
    rng = np.random.default_rng(5)
    for law in ("ct_task", "osc"):
        q, dq = rng.uniform(-2, 2, 7), rng.uniform(-1, 1, 7)
        x = _inputs(rng, robot, reference, q)
        J = reference.frame(robot.tip_frame, q, dq)[2]
        without = dict(x, kp_null=np.zeros(7), kv_null=np.zeros(7))
        change = reference.fd(q, dq, _call(functions[law], q, dq, x)) - reference.fd(
            q, dq, _call(functions[law], q, dq, without))
        assert np.abs(change).max() > 1e-3  # the posture term does act ...
        assert np.abs(J @ change).max() < TASK_ACCELERATION * np.abs(change).max() * 1e3  # ... but not on the tip


def test_ct_task_and_osc_agree_on_a_square_jacobian():
    """UR5: 6 joints, 6 rows, no null space: both laws give ddq = J^-1 (a - J' dq)."""
    robot = spec.load(robot_data(UR5))
    _, functions = _functions(robot)
    reference = pinocchio_reference.reference_for(robot)
    rng = np.random.default_rng(9)
    for _ in range(10):
        q, dq = rng.uniform(-2, 2, 6), rng.uniform(-1, 1, 6)
        x = _inputs(rng, robot, reference, q)
        a, b = _call(functions["ct_task"], q, dq, x), _call(functions["osc"], q, dq, x)
        assert np.abs(a - b).max() / np.abs(a).max() < TASK_ACCELERATION


def test_damping_bounds_the_torque_at_the_wrist_singularity():
    """UR5 with wrist_2 = 0 (axes of wrist 1 and 3 aligned, J of rank 5): without damping
    the torque is not finite or huge; with lambda = 0.05 it stays of the order of gravity."""
    robot = spec.load(robot_data(UR5))
    _, functions = _functions(robot)
    reference = pinocchio_reference.reference_for(robot)
    rng = np.random.default_rng(3)
    q = np.array([0.3, -1.2, 1.4, -0.8, 1e-9, 0.4])
    x = _inputs(rng, robot, reference, q)
    gravity = np.abs(reference.G(q)).max()
    for law in ("ct_task", "osc"):
        exact = _call(functions[law], q, np.zeros(6), x, 0.0)
        damped = _call(functions[law], q, np.zeros(6), x, 0.05)
        assert not np.isfinite(exact).all() or np.abs(exact).max() > 1e4 * gravity
        assert np.abs(damped).max() < 50 * gravity


def _closed_form(t, e0, de0, kp, kv):
    """e(t) of e'' + kv e' + kp e = 0 (each axis), by the matrix exponential of its state."""
    from scipy.linalg import expm

    A = np.array([[0.0, 1.0], [-kp, -kv]])
    return np.array([[(expm(A * ti) @ [a, b])[0] for a, b in zip(e0, de0)] for ti in t])


@pytest.mark.parametrize("law", ["ct_task", "osc"])
def test_planar2_task_error_decays_like_the_closed_form(law):
    """planar2 started away from its reference (q0 != q-rest) on a line: the tip error
    follows e'' + kv e' + kp e = 0 from e(0) = pr(0) - p(q0), e'(0) = v_r(0) - J dq0 = 0."""
    robot = spec.load("planar2")
    q_rest, q0 = [0.3, 1.2], [0.35, 1.1]
    kp, kv = 49.0, 10.0  # wn = 7, zeta = 5/7: an underdamped decay, not the double pole
    options = from_fields({"law.controller": law, "law.kp": [kp], "law.kv": [kv], "reference.task": "line", "reference.q_rest": q_rest, "initial.q": q0, "timing.mode": "continuous", "timing.duration": 1.5, "reference.delta": [0.1, -0.05, 0.0], "reference.move_time": 1.0, "logging.every": 10})
    result = closed_loop.simulate_spec(robot, options)
    ex = result.block("ex")[:, :2]
    expected = _closed_form(result.t, ex[0], [0.0, 0.0], kp, kv)
    assert np.abs(ex[0]).min() > 1e-2  # a real initial error
    assert np.abs(ex - expected).max() < CLOSED_LOOP


def test_task_columns_of_the_csv():
    robot = spec.load("planar2")
    options = from_fields({"law.controller": "ct_task", "reference.task": "circle", "reference.q_rest": [0.3, 1.2], "timing.duration": 0.2, "logging.every": 50})
    result = closed_loop.simulate_spec(robot, options)
    assert result.columns[-18:] == tuple(f"{g}{k}" for g in ("x", "xr", "ex") for k in range(1, 7))
    np.testing.assert_allclose(result.block("ex")[:, :3], result.block("xr")[:, :3] - result.block("x")[:, :3],
                               atol=1e-15)
    assert kinematics.task_rows(pipeline.symbolic_model(robot)) == (0, 1)


@pytest.mark.parametrize("argv, message", [
    (["--controller", "ct_task"], "--task-trajectory"),
    (["--controller", "ct_pd", "--task-trajectory", "line"], "needs a task-space --controller"),
    (["--controller", "ct_pd", "--damping", "0.1"], "--damping: only used with --task-trajectory"),
    (["--controller", "osc", "--task-trajectory", "line", "--kp", "1,2,3"], "6 task gains"),
    (["--controller", "osc", "--task-trajectory", "circle", "--task-delta", "0,0,1"], "only used with"),
    (["--controller", "osc", "--task-trajectory", "pose", "--task-rotate", "4,0,0"], "< pi"),
])
def test_bad_task_options(argv, message, tmp_path, capsys):
    out = tmp_path / "o.csv"
    assert_input_error(["simulate", "planar2", *argv, "--duration", "0.1", "--csv", str(out)], capsys, message, out)


def test_simulate_verb_writes_the_task_plot(tmp_path):
    png = tmp_path / "task.png"
    assert commands.main(["simulate", "planar2", "--controller", "osc", "--task-trajectory", "pose",
                          "--q-rest", "0.3,1.2", "--duration", "0.5", "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
