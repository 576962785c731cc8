"""The catalog of control laws (ctgen.codegen.laws): each generated law against the book's
formula in numpy, and each closed loop in the C runtime against an independent Python
simulation of the same law; the error bound (3.4-31) under a bounded disturbance."""

from __future__ import annotations

import numpy as np
import pytest
import reference_controllers as ref
import reference_planar2 as book
from conftest import assert_input_error

from ctgen import commands
from ctgen.build import host
from ctgen.codegen.laws import law_names
from ctgen.simulate.closed_loop import parse_csv

ALL_LAWS = law_names("joint")
KP, KV, KI = 100.0, 20.0, 100.0
H = 1e-3
#: Generated law and numpy formula evaluate the same expression in double precision:
#: a few dozen flops, so 1e-12 relative to the torque (and to 1 N m near zero) is
#: rounding with three orders of margin.
SAME_FORMULA = 1e-12
#: The C runtime and the numpy loop run the same RK4 on the same equations; they differ
#: by rounding accumulated over the steps (as in tests/simulate/test_closed_loop.py).
SAME_SCHEME = 1e-10


def test_the_c_binding_is_built_from_the_catalog(planar2_dir):
    """ctgen_sim's controller table comes from the header's <R>_CONTROLLERS X-macro: its
    list of known laws (printed for an unknown one) is the catalog, in catalog order."""
    import subprocess

    program = host.build_runtime_program(planar2_dir, "planar2")
    done = subprocess.run([str(program), "--controller", "nonesuch", "--duration", "0.01"], capture_output=True, text=True)
    assert done.returncode == 2
    known = done.stderr.split("known:")[1].split()
    # joint laws, then the task, adaptive and robust laws (<R>_TASK_CONTROLLERS, ...)
    assert tuple(known) == law_names("joint") + law_names("task") + law_names("adaptive") + law_names("robust")
    header = (planar2_dir / "planar2.h").read_text()
    # ct_pid takes ddqr and has the integral state; pd_joint takes neither (Table 3.4-1)
    assert "#define PLANAR2_CONTROLLERS(X) X(ct_pd, 1, 0) X(ct_pid, 1, 1)" in header
    assert "X(pd_joint, 0, 0)" in header and "X(pid_joint, 0, 1)" in header


@pytest.fixture(scope="module")
def laws(planar2_dir):
    return host.load_library(planar2_dir, "planar2", ALL_LAWS)


def _law_inputs(name, q, dq, z, qr, dqr, ddqr):
    """The generated function's documented input order (header of planar2.h)."""
    head = [q, dq, qr, dqr] + ([ddqr] if name.startswith("ct_") else [])
    integral = name in ref.INTEGRAL_LAWS
    return head + ([z] if integral else []) + [np.full(2, KP), np.full(2, KV)] + (
        [np.full(2, KI)] if integral else [])


@pytest.mark.parametrize("name", ALL_LAWS)
def test_generated_law_is_the_books_formula(laws, name):
    rng = np.random.default_rng(5)
    for _ in range(200):
        q, dq, z, qr, dqr, ddqr = (rng.uniform(-2, 2, 2) for _ in range(6))
        outputs = laws[name](*_law_inputs(name, q, dq, z, qr, dqr, ddqr))
        expected = ref.law_torque(name, q, dq, z, qr, dqr, ddqr, KP, KV, KI)
        scale = max(np.abs(expected).max(), 1.0)
        assert np.abs(outputs[0] - expected).max() / scale < SAME_FORMULA
        if name in ref.INTEGRAL_LAWS:
            np.testing.assert_array_equal(outputs[1], qr - q)  # dz = e, one subtraction


def _simulate(tmp_path, name, *options):
    csv = tmp_path / f"{name}.csv"
    argv = ["simulate", "planar2", "--controller", name, "--kp", str(KP), "--kv", str(KV),
            "--ki", str(KI), "--duration", "2", "--csv", str(csv), *options]
    assert commands.main(argv) == 0
    return parse_csv(csv.read_text())


def _start_on_trajectory():
    qr, dqr, _ = book.sine_reference(0.0)
    return np.concatenate([qr, dqr])


def _assert_same_run(result, t, x):
    np.testing.assert_allclose(result.t, t, atol=1e-12)
    assert np.max(np.abs(result.block("q") - x[:, :2])) < SAME_SCHEME
    assert np.max(np.abs(result.block("dq") - x[:, 2:])) < SAME_SCHEME


@pytest.mark.parametrize("name", ALL_LAWS)
def test_ctgen_simulate_matches_python_simulation_of_the_law(tmp_path, name):
    """Continuous timing, from rest at q = 0 so that every law has a transient to show."""
    result = _simulate(tmp_path, name, "--timing", "continuous", "--start", "zero")
    t, x = ref.closed_loop(name, np.zeros(4), 2.0, H, KP, KV, KI)
    _assert_same_run(result, t, x)


@pytest.mark.parametrize("name", ["ct_pid", "pid_joint"])
def test_sampled_integral_laws_match_python(tmp_path, name):
    """Digital PID: torque held over Ts = 5 ms, z advanced by Ts e at each sample."""
    result = _simulate(tmp_path, name, "--timing", "sampled", "--sample-period", "0.005")
    t, x = ref.closed_loop(name, _start_on_trajectory(), 2.0, H, KP, KV, KI,
                           timing="sampled", sample_period=0.005)
    _assert_same_run(result, t, x)


def test_torque_saturation_matches_python_and_clips(tmp_path):
    limits = [25.0, 8.0]
    result = _simulate(tmp_path, "ct_pd", "--timing", "continuous", "--start", "zero",
                       "--tau-max", "25,8")
    t, x = ref.closed_loop("ct_pd", np.zeros(4), 2.0, H, KP, KV, KI, tau_max=limits)
    _assert_same_run(result, t, x)
    tau = result.block("tau")
    assert np.all(np.abs(tau) <= limits)
    assert np.any(np.abs(tau[:, 0]) == 25.0)  # the limit is reached, so it mattered


def test_sinusoidal_disturbance_matches_python(tmp_path):
    result = _simulate(tmp_path, "ct_pid", "--timing", "continuous", "--disturbance", "0.5,-0.3",
                       "--disturbance-amp", "1,0.5", "--disturbance-period", "0.7")

    def tau_d(s):
        return np.array([0.5, -0.3]) + np.array([1.0, 0.5]) * np.sin(2 * np.pi * s / 0.7)

    t, x = ref.closed_loop("ct_pid", _start_on_trajectory(), 2.0, H, KP, KV, KI, disturbance=tau_d)
    _assert_same_run(result, t, x)


#: Continuous timing with an exact model leaves only integration error, 1e-12 rad
#: (README); this allowance covers it with margin and is 1e-7 of the bound.
INTEGRATION_ALLOWANCE = 1e-9


def test_error_bound_for_a_bounded_disturbance(tmp_path):
    """Lewis eq. (3.4-31): with critical damping |e_i(t)| <= m_bar d_bar / kp, m_bar the
    bound on ||M^-1|| and d_bar on ||tau_d||. (Critically damped, the impulse response
    t e^(-wn t) of 1/(s^2 + kv s + kp) is positive with integral 1/kp, so the bound holds
    pointwise in time from a zero initial error.)"""
    # Along the eigenvector of M(q2 = 0)'s smallest eigenvalue, where ||M^-1|| peaks
    # (q2 stays within 0.1 rad of 0 on this trajectory), so the bound is nearly reached.
    direction = np.linalg.eigh(book.inertia_matrix(np.zeros(2)))[1][:, 0]
    const, amp, period = 0.9 * direction, 0.1 * direction, 0.8
    d_bar = np.linalg.norm(const) + np.linalg.norm(amp)  # ||tau_d(t)||_2 <= d_bar
    bound = ref.inverse_inertia_bound() * d_bar / KP
    disturbance = ("--disturbance", ",".join(repr(float(v)) for v in const), "--disturbance-amp",
                   ",".join(repr(float(v)) for v in amp), "--disturbance-period", str(period))
    result = _simulate(tmp_path, "ct_pd", "--timing", "continuous", *disturbance)
    worst = np.abs(result.block("e")).max()
    print(f"worst |e| = {worst:.4e} rad, bound m_bar d_bar / kp = {bound:.4e} rad")
    assert worst <= bound + INTEGRATION_ALLOWANCE
    # The bound is nearly attained, so it is the book's bound being checked, not slack.
    assert worst > 0.8 * bound
    # A gain four times smaller violates the bound computed for kp = 100, so the check bites.
    weak = _simulate(tmp_path, "ct_pd", "--timing", "continuous", "--kp", "25", "--kv", "10",
                     *disturbance)
    assert np.abs(weak.block("e")).max() > bound


def test_pd_joint_at_a_set_point_settles_where_kp_e_balances_gravity(tmp_path):
    """Classical PD at rest: kp e = G(q), so e_i = G_i(q) / kp (no model in the law); the
    integral of pid_joint removes that error."""
    common = ("--trajectory", "quintic", "--q-start", "0", "--q-end", "0.5,-0.3", "--move-time", "1",
              "--duration", "8", "--timing", "continuous")
    pd = _simulate(tmp_path, "pd_joint", *common, "--kp", "400", "--kv", "60")
    q_final = pd.block("q")[-1]
    np.testing.assert_allclose(pd.block("e")[-1], book.gravity_terms(q_final) / 400, rtol=1e-6)
    pid = _simulate(tmp_path, "pid_joint", *common, "--kp", "400", "--kv", "60", "--ki", "400")
    assert np.abs(pid.block("e")[-1]).max() < 1e-3 * np.abs(pd.block("e")[-1]).max()


def test_header_states_the_pid_stability_condition(planar2_dir):
    header = (planar2_dir / "planar2.h").read_text()
    assert "stable (Routh-Hurwitz) if and only if kp > 0, kv > 0 and 0 < ki < kp kv" in header


@pytest.mark.parametrize("argv, message", [
    (["--controller", "lqr"], "invalid choice"),
    (["--tau-max", "0"], "must be > 0"),
    (["--disturbance-amp", "1"], "go together"),
])
def test_bad_controller_options_are_one_line_exit_2(tmp_path, capsys, argv, message):
    csv = tmp_path / "x.csv"
    assert_input_error(["simulate", "planar2", *argv, "--csv", str(csv)], capsys, message, csv)


def test_divergence_is_one_line_exit_1_and_writes_nothing(tmp_path, capsys):
    """ct_approx at Ts = 50 ms: the neglected couplings plus the hold destabilise the loop."""
    csv = tmp_path / "x.csv"
    argv = ["simulate", "planar2", "--controller", "ct_approx", "--timing", "sampled",
            "--sample-period", "0.05", "--csv", str(csv)]
    assert commands.main(argv) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "simulation diverged" in err
    assert not csv.exists()


@pytest.mark.parametrize("name", ["ct_pd", "ct_approx"])
def test_controller_model_from_a_second_parameter_set_matches_python(tmp_path, name):
    """--ctrl-param: the law's M_hat, N_hat from m2 = 1.5 kg, a2 = 0.9 m while the plant keeps
    the book's arm; the numpy loop uses the book's formulas at those values."""
    result = _simulate(tmp_path, name, "--timing", "continuous", "--ctrl-param", "m2=1.5",
                       "--ctrl-param", "a2=0.9")
    model = dict(m2=1.5, a2=0.9)
    t, x = ref.closed_loop(name, _start_on_trajectory(), 2.0, H, KP, KV, KI, model=model)
    _assert_same_run(result, t, x)
    exact = _simulate(tmp_path, name, "--timing", "continuous")
    # the second parameter set was used: the error moves by far more than the 1e-10 agreement
    assert np.abs(result.block("e") - exact.block("e")).max() > 1e-3


def test_unknown_controller_parameter_is_one_line_exit_2(tmp_path, capsys):
    csv = tmp_path / "x.csv"
    assert_input_error(["simulate", "planar2", "--ctrl-param", "m9=1", "--csv", str(csv)], capsys,
                       "has no parameter 'm9'", csv)


def test_robust_ct_is_the_outer_loop_with_the_lyapunov_direction(planar2_dir):
    """robust_ct against the book's M and N of planar2 in numpy, with P from scipy's
    Lyapunov solver: tau = M (ddqr + kv e' + kp e + w) + N, w = rho z / |z| outside the
    boundary layer and rho z / eps inside, z = p12 e + p22 e' per joint."""
    from scipy.linalg import solve_continuous_lyapunov

    law = host.load_library(planar2_dir, "planar2", ("robust_ct",))["robust_ct"]
    rng = np.random.default_rng(8)
    inside = outside = 0
    for _ in range(200):
        q, dq, qr, dqr, ddqr = (rng.uniform(-2, 2, 2) for _ in range(5))
        kp, kv = rng.uniform(10, 200, 2), rng.uniform(5, 40, 2)
        rho, eps = rng.uniform(0.1, 20), 10 ** rng.uniform(-3, 0)
        e, de = qr - q, dqr - dq
        P = [solve_continuous_lyapunov(np.array([[0, 1], [-a, -b]]).T, -np.eye(2)) for a, b in zip(kp, kv)]
        z = np.array([p[0, 1] * ei + p[1, 1] * dei for p, ei, dei in zip(P, e, de)])
        w = rho * z / max(np.linalg.norm(z), eps)
        inside, outside = inside + (np.linalg.norm(z) <= eps), outside + (np.linalg.norm(z) > eps)
        expected = book.inertia_matrix(q) @ (ddqr + kv * de + kp * e + w) + book.nonlinear_terms(q, dq)
        tau = law(q, dq, qr, dqr, ddqr, kp, kv, [rho], [eps])
        assert np.abs(tau - expected).max() / max(np.abs(expected).max(), 1.0) < SAME_FORMULA
    assert inside > 20 and outside > 20  # both branches were exercised
