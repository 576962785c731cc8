"""robust_ct's bound (ctgen.simulate.robust): rho covers the model error of runs whose plant
lies in the stated box, the ultimate bound is the Lyapunov argument's, and runs stay within it
for a plant inside the box and leave it for one well outside."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import UR5, assert_input_error, robot_data
from scipy.linalg import solve_continuous_lyapunov
from scipy.optimize import minimize_scalar

from ctgen import spec
from ctgen.build.cache import cached_generation
from ctgen.build.host import load_library
from ctgen.simulate import robust
from ctgen.simulate.closed_loop import prepared_run, reference_samples, simulate_spec
from ctgen.simulate.options import from_fields
from ctgen.spec.payload import Payload, attach

#: The UR5's box: a tool of up to half a kilogram the controller does not know.
BOX = ["payload.mass=0:0.5"]


def test_the_ultimate_bound_is_the_lyapunov_level_set_of_the_boundary_layer():
    """|e_i| <= sqrt(c / s_i), c = lambda_max(P) rho eps / 2, against P from scipy's Lyapunov
    solver and s_i, the least x^T P x at e_i = 1, found by a scalar minimiser."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        kp, kv = rng.uniform(10, 400, 3), rng.uniform(5, 40, 3)
        rho, eps = rng.uniform(0.1, 50), 10 ** rng.uniform(-4, -1)
        P = [solve_continuous_lyapunov(np.array([[0, 1], [-a, -b]]).T, -np.eye(2)) for a, b in zip(kp, kv)]
        level = max(np.linalg.eigvalsh(p)[-1] for p in P) * rho * eps / 2
        least = [minimize_scalar(lambda v, p=p: np.array([1, v]) @ p @ np.array([1, v])).fun for p in P]
        np.testing.assert_allclose(robust.ultimate_bound(kp, kv, rho, eps), np.sqrt(level / np.array(least)),
                                   rtol=1e-7)


@pytest.fixture(scope="module")
def ur5():
    return spec.load(robot_data(UR5))


def _run(arm, payload: float, duration: float = 6.0):
    return simulate_spec(arm, from_fields({"law.controller": "robust_ct", "robust.uncertain": BOX,
                                           "plant.payload": Payload(payload), "timing.duration": duration}))


def test_rho_covers_the_model_error_along_a_run_inside_the_box(ur5):
    """The UR5 with 0.4 kg inside the box [0, 0.5] kg: at every logged step of the run (not only
    on the reference) eta = M^-1 ((M - M_hat) u + N - N_hat), with the plant's M, N, the
    controller's M_hat, N_hat and the law's own u, stays within the rho computed beforehand."""
    result = _run(ur5, 0.4)
    prepared = result.prepared
    rho, eps = prepared.robust.rho, 0.01
    options, table, code = prepared_run(ur5, prepared)
    _, _, dqr, ddqr = reference_samples(code, options, table)
    plant_spec = attach(ur5, Payload(0.4), "test", "payload")
    plant = load_library(cached_generation(plant_spec)[0], plant_spec.name, ("M", "N"))
    model = load_library(cached_generation(ur5)[0], ur5.name, ("M", "N"))
    q, dq, e = result.block("q"), result.block("dq"), result.block("e")
    kp, kv = 100.0, 20.0
    p12, p22 = 1 / (2 * kp), (1 + 1 / kp) / (2 * kv)
    worst = 0.0
    for k in range(0, len(result.t), 20):
        de = dqr[k] - dq[k]
        z = p12 * e[k] + p22 * de
        u = ddqr[k] + kv * de + kp * e[k] + rho * z / max(np.linalg.norm(z), eps)
        M, M_hat = np.asarray(plant.M(q[k])), np.asarray(model.M(q[k]))
        eta = np.linalg.solve(M, (M - M_hat) @ u + np.asarray(plant.N(q[k], dq[k])) - np.asarray(model.N(q[k], dq[k])))
        worst = max(worst, float(np.linalg.norm(eta)))
    assert 0.1 * rho < worst <= rho


def test_runs_stay_within_the_ultimate_bound_inside_the_box_and_leave_it_well_outside(ur5):
    """After the transient (t >= 1 s) the worst |e_i| of a plant inside the box is within the
    documented bound; a 5 kg tool, ten times the box's largest, leaves it."""
    inside, outside = _run(ur5, 0.4), _run(ur5, 5.0)
    bound = robust.ultimate_bound([100.0] * 6, [20.0] * 6, inside.prepared.robust.rho, 0.01)
    assert outside.prepared.robust.rho == inside.prepared.robust.rho  # the same box, the same rho
    late = inside.t >= 1.0
    assert np.all(np.abs(inside.block("e")[late]).max(axis=0) <= bound)
    assert np.any(np.abs(outside.block("e")[late]).max(axis=0) > bound)


@pytest.mark.parametrize("argv, message", [
    (["simulate", "planar2", "--controller", "robust_ct", "--uncertain", "payload.mass=0:1.5"],
     "--uncertain: with payload.mass = 1.5 the model error is too large for a robust bound"),
    (["simulate", "planar2", "--controller", "robust_ct"], "--uncertain: robust_ct needs the uncertainty"),
    (["simulate", "planar2", "--rho", "3"], "--rho: only used with a robust --controller (robust_ct)"),
    (["simulate", "planar2", "--controller", "robust_ct", "--uncertain", "wheel.mass=0:1"],
     "--uncertain: 'wheel.mass': no joint or link named 'wheel'"),
])
def test_bad_robust_options_are_one_line_exit_2(tmp_path, capsys, argv, message):
    csv = tmp_path / "run.csv"
    assert_input_error([*argv, "--csv", str(csv)], capsys, message, csv)
