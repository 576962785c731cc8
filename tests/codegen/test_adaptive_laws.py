"""The adaptive laws of the catalog (slotine_li, adaptive_ct) against Pinocchio at an estimate
theta_hat that is not the arm's: the torque from Pinocchio's M, C and g of the bodies
theta_hat describes, the estimate's rate from the Slotine-Li regressor (slotine_li) or the
standard regressor and Pinocchio's M of the estimate (adaptive_ct); the law's one-pass
recursion (ctgen.dynamics.slotine_li) against the AD construction of the same quantities; and
each law's Lyapunov function non-increasing along a closed loop integrated here."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from conftest import arm_spec
from scipy.integrate import solve_ivp
from scipy.linalg import solve_continuous_lyapunov

from ctgen import spec
from ctgen.codegen import functions, laws, pipeline, regressor
from ctgen.common.verification import EXACT_TOLERANCE, random_states, relative_error
from ctgen.dynamics.regressor import slotine_li_torque, standard_count, standard_values
from ctgen.verify import pinocchio_reference

ARMS = ("ur5", "panda", "puma560")
SAMPLES = 10


class _Arm:
    """One arm's adaptive laws as CasADi functions, its nominal theta, and Pinocchio's
    model with the bodies of another theta."""

    def __init__(self, name: str):
        self.spec = pinocchio_reference.without_friction(arm_spec(name))
        self.model = pipeline.symbolic_model(self.spec)
        self.n = self.spec.nq
        self.law = laws.adaptive_law_function(self.model, laws.law("slotine_li")).function
        self.adaptive_ct = laws.adaptive_law_function(self.model, laws.law("adaptive_ct")).function
        rng = np.random.default_rng(31)
        nominal = standard_values(self.model.chain, self.spec.parameter_values)
        self.theta = nominal * rng.uniform(0.7, 1.3, nominal.size)  # the estimate: not the arm
        bodies = 10 * self.n
        self.theta[bodies::3] = rng.uniform(0.1, 1.0, self.n)      # fv
        self.theta[bodies + 1::3] = rng.uniform(0.1, 0.5, self.n)  # fc
        self.theta[bodies + 2::3] = rng.uniform(0.0, 0.1, self.n)  # armature
        # a body of no mass (the Puma's first) has no centre for Pinocchio: give it 0.1 kg
        self.theta[0:bodies:10] = np.maximum(self.theta[0:bodies:10], 0.1)
        self.gamma = rng.uniform(0.5, 2.0, nominal.size)
        self.ref = pinocchio_reference.reference_for(self.spec)
        for i in range(self.n):
            self.ref.model.inertias[i + 1] = self.ref.pin.Inertia.FromDynamicParameters(self.theta[10 * i:10 * i + 10])
        self.ref.model.armature[:] = self.theta[bodies + 2::3]
        self.ref.data = self.ref.model.createData()

    def friction(self, dq):
        return self.theta[10 * self.n::3] * dq + self.theta[10 * self.n + 1::3] * np.sign(dq)



@pytest.fixture(scope="module", params=ARMS)
def arm(request):
    return _Arm(request.param)


def test_slotine_li_is_pinocchios_m_c_g_of_the_estimate_plus_kd_s(arm):
    """tau = M(theta_hat) ddq_r + C(theta_hat) dq_r + g(theta_hat) + F(dq) + Kd s with
    dq_r = dqr + Lambda e, ddq_r = ddqr + Lambda e', s = e' + Lambda e; and dtheta_hat =
    Gamma Yr^T s, Yr^T s as Pinocchio's regressor transposed: Yr = Y(q, dq, ddq_r) with
    the velocity product C(dq) dq_r (Yr is linear in the velocity pair's symmetric part)."""
    rng = np.random.default_rng(32)
    ref, n = arm.ref, arm.n
    for q, dq, ddqr, _ in random_states(n, SAMPLES, seed=33):
        qr, dqr = q + rng.normal(0, 0.1, n), dq + rng.normal(0, 0.3, n)
        lam, kd = rng.uniform(1, 10, n), rng.uniform(5, 50, n)
        e, de = qr - q, dqr - dq
        s, dq_r, ddq_r = de + lam * e, dqr + lam * e, ddqr + lam * de
        tau, rate = (np.array(x).ravel() for x in arm.law(q, dq, qr, dqr, ddqr, arm.theta, lam, kd,
                                                                          arm.gamma))
        expected = ref.M(q) @ ddq_r + ref.C(q, dq) @ dq_r + ref.G(q) + arm.friction(dq) + kd * s
        assert relative_error(tau, expected) < EXACT_TOLERANCE
        # Yr^T s from the Christoffel C: s^T C(q, dq) dq_r = the C-part of Y(q, dq, .)^T s,
        # checked column by column against the regressor of the generated Yr
        Yr = np.array(regressor.slotine_li_function(arm.model).function(q, dq, dq_r, ddq_r))
        assert relative_error(rate, arm.gamma * (Yr.T @ s)) < EXACT_TOLERANCE


def _lyapunov_z(kp, kv, e, de) -> np.ndarray:
    """B^T P x per joint, P solving A^T P + P A = -I for A = [[0, 1], [-kp, -kv]] (scipy's
    Bartels-Stewart, not the closed form the law uses)."""
    out = []
    for kp_i, kv_i, e_i, de_i in zip(kp, kv, e, de):
        A = np.array([[0.0, 1.0], [-kp_i, -kv_i]])
        P = solve_continuous_lyapunov(A.T, -np.eye(2))
        out.append((P @ [e_i, de_i])[1])
    return np.array(out)


def test_adaptive_ct_is_pinocchios_computed_torque_of_the_estimate(arm):
    """Craig, Hsu and Sastry's law at theta_hat: tau = M(theta_hat) v + C(theta_hat) dq +
    g(theta_hat) + F(dq), v = ddqr + Kv e' + Kp e (Pinocchio of the bodies theta_hat
    describes), and dtheta_hat = Gamma Y(q, dq, ddq)^T M(theta_hat)^-1 z with Y the generated
    standard regressor at the measured ddq and z = B^T P x from scipy's Lyapunov solver."""
    rng = np.random.default_rng(36)
    ref, n = arm.ref, arm.n
    Y_of = regressor.regressor_function(arm.model).function
    for q, dq, ddqr, ddq in random_states(n, SAMPLES, seed=37):
        qr, dqr = q + rng.normal(0, 0.1, n), dq + rng.normal(0, 0.3, n)
        kp, kv = rng.uniform(20, 200, n), rng.uniform(5, 30, n)
        e, de = qr - q, dqr - dq
        tau, rate = (np.array(x).ravel() for x in arm.adaptive_ct(q, dq, qr, dqr, ddqr, arm.theta, kp, kv,
                                                                  arm.gamma, ddq))
        v = ddqr + kv * de + kp * e
        expected = ref.M(q) @ v + ref.C(q, dq) @ dq + ref.G(q) + arm.friction(dq)
        assert relative_error(tau, expected) < EXACT_TOLERANCE
        w = np.linalg.solve(ref.M(q), _lyapunov_z(kp, kv, e, de))
        Y = np.array(Y_of(q, dq, ddq))
        assert relative_error(rate, arm.gamma * (Y.T @ w)) < EXACT_TOLERANCE


def test_slotine_li_regressor_times_the_estimate_is_pinocchios(arm):
    """The generated Yr at theta_hat (a second construction, the Jacobian) is Pinocchio's."""
    rng = np.random.default_rng(34)
    for q, dq, ddq_r, _ in random_states(arm.n, SAMPLES, seed=35):
        dq_r = rng.normal(size=arm.n)
        Yr = np.array(regressor.slotine_li_function(arm.model).function(q, dq, dq_r, ddq_r))
        expected = arm.ref.M(q) @ ddq_r + arm.ref.C(q, dq) @ dq_r + arm.ref.G(q) + arm.friction(dq)
        assert relative_error(Yr @ arm.theta, expected) < EXACT_TOLERANCE


#: The AD comparison's arms: the URDF arms, a built-in of revolute joints and the Stanford
#: arm, whose third joint is prismatic.
AD_ARMS = ("ur5", "panda", "puma560", "stanford")


def _ad_slotine_li(model) -> ca.Function:
    """The law as it was built before the one-pass recursion, with the generated law's
    inputs: tau = slotine_li_torque(...) + Kd s (two Newton-Euler passes and a directional
    derivative) and dtheta_hat = Gamma times the reverse-mode gradient of s^T Yr theta_hat."""
    n = model.nq
    qr, dqr, ddqr, lam, kd = (ca.SX.sym(name, n) for name in ("qr", "dqr", "ddqr", "lambda", "kd"))
    theta, gamma = ca.SX.sym("theta_hat", standard_count(n)), ca.SX.sym("gamma", standard_count(n))
    e, de = qr - model.q, dqr - model.dq
    s = de + lam * e
    estimate = slotine_li_torque(model.chain, model.algebra, model.dq + s, ddqr + lam * de, theta)
    rate = gamma * ca.gradient(ca.dot(s, estimate), theta)
    inputs = [model.q, model.dq, qr, dqr, ddqr, theta, lam, kd, gamma] + ([model.p] if model.p is not None else [])
    return ca.Function("ad_slotine_li", inputs, [estimate + kd * s, rate])


@pytest.mark.parametrize("name", AD_ARMS)
def test_slotine_li_recursion_is_the_ad_construction(name):
    """The generated law's tau and dtheta_hat (ctgen.dynamics.slotine_li, one recursion, Yr^T s
    in closed form) equal the AD construction's to rounding, at seeded random states,
    estimates theta_hat (any numbers: the identity is algebraic) and gains."""
    model = pipeline.symbolic_model(arm_spec(name))
    n = model.nq
    if name == "stanford":
        assert [joint.kind for joint in model.chain.joints].count("prismatic") == 1
    law = laws.adaptive_law_function(model, laws.law("slotine_li")).function
    reference = _ad_slotine_li(model)
    rng = np.random.default_rng(36)
    for q, dq, ddqr, _ in random_states(n, SAMPLES, seed=37):
        qr, dqr = q + rng.normal(0, 0.1, n), dq + rng.normal(0, 0.3, n)
        theta = rng.normal(0, 1, standard_count(n))
        args = (q, dq, qr, dqr, ddqr, theta, rng.uniform(1, 10, n), rng.uniform(5, 50, n),
                rng.uniform(0.5, 2.0, standard_count(n)))
        tau, rate = (np.array(x).ravel() for x in law(*args))
        tau_ad, rate_ad = (np.array(x).ravel() for x in reference(*args))
        assert relative_error(tau, tau_ad) < EXACT_TOLERANCE
        assert relative_error(rate, rate_ad) < EXACT_TOLERANCE


def test_slotine_li_lyapunov_function_does_not_increase():
    """planar2 whose tip mass is 1.5 kg, the controller's estimate starting at the spec's
    1 kg, the tip body's ten entries of theta_hat adapting: along the closed loop
    (integrated here, tight tolerances), V = s^T M s / 2 + theta_tilde^T Gamma^-1
    theta_tilde / 2 never rises by more than the integrator's error, and s goes to zero."""
    from ctgen.codegen.pipeline import GenerationOptions

    arm = spec.load("planar2")
    model = pipeline.symbolic_model(arm, GenerationOptions(symbolic_parameters=True))
    n, law = arm.nq, laws.adaptive_law_function(model, laws.law("slotine_li")).function
    M = functions.inertia_matrix_function(model).function
    fd = functions.forward_dynamics_function(model).function
    nominal = dict(arm.parameters)
    plant_p = np.array([{**nominal, "m2": 1.5}[k] for k in model.parameter_names])
    truth = standard_values(model.chain, {arm.symbols[k]: v for k, v in zip(model.parameter_names, plant_p)})
    start = standard_values(model.chain, arm.parameter_values)
    gamma = np.zeros(truth.size)
    gamma[10:20] = 2.0  # body 2's ten: its mass moves its first moment and inertia about the joint frame
    assert np.array_equal(truth[:10], start[:10]) and np.array_equal(truth[20:], start[20:])
    p = np.array([nominal[k] for k in model.parameter_names])  # the law's kinematics: the spec's
    lam, kd = np.full(n, 5.0), np.full(n, 20.0)

    def reference(t):
        return np.sin(t) * np.array([1, 1]), np.cos(t) * np.array([1, 1]), -np.sin(t) * np.array([1, 1])

    def rhs(t, x):
        q, dq, theta = x[:n], x[n:2 * n], x[2 * n:]
        qr, dqr, ddqr = reference(t)
        tau, rate = (np.array(v).ravel() for v in law(q, dq, qr, dqr, ddqr, theta, lam, kd, gamma, p))
        return np.concatenate([dq, np.array(fd(q, dq, tau, plant_p)).ravel(), rate])

    def lyapunov(t, x) -> tuple[float, float]:
        """V's two terms: the tracking part s^T M s / 2 and the estimate's part."""
        q, dq, theta = x[:n], x[n:2 * n], x[2 * n:]
        qr, dqr, _ = reference(t)
        s = dqr - dq + lam * (qr - q)
        tilde = (theta - truth)[gamma > 0]
        return 0.5 * s @ np.array(M(q, plant_p)) @ s, 0.5 * tilde @ (tilde / gamma[gamma > 0])

    x0 = np.concatenate([[0.3, -0.2], [0.0, 0.0], start])
    run = solve_ivp(rhs, (0, 6), x0, t_eval=np.linspace(0, 6, 601), rtol=1e-9, atol=1e-11, method="DOP853")
    tracking, estimate = np.array([lyapunov(t, x) for t, x in zip(run.t, run.y.T)]).T
    V = tracking + estimate
    assert run.success and V[0] > 0.1
    assert np.max(np.diff(V)) < 1e-8 * V[0]  # the integrator's error, not the law's
    # s goes to zero (Barbalat); theta_tilde need not without persistent excitation
    assert tracking[-1] < 1e-3 * tracking[0]


def test_adaptive_ct_lyapunov_function_decreases_by_the_tracking_error():
    """planar2 whose tip mass is 1.5 kg, adaptive_ct's estimate starting at the spec's 1 kg,
    the tip body's ten entries adapting, the update fed the plant's own acceleration: along
    the closed loop (integrated here, tight tolerances) V = x^T P x + theta_tilde^T Gamma^-1
    theta_tilde never rises by more than the integrator's error, and V(end) - V(0) is the
    integral of -|x|^2 (A^T P + P A = -I)."""
    from ctgen.codegen.pipeline import GenerationOptions

    arm = spec.load("planar2")
    model = pipeline.symbolic_model(arm, GenerationOptions(symbolic_parameters=True))
    n, law = arm.nq, laws.adaptive_law_function(model, laws.law("adaptive_ct")).function
    fd = functions.forward_dynamics_function(model).function
    nominal = dict(arm.parameters)
    plant_p = np.array([{**nominal, "m2": 1.5}[k] for k in model.parameter_names])
    truth = standard_values(model.chain, {arm.symbols[k]: v for k, v in zip(model.parameter_names, plant_p)})
    start = standard_values(model.chain, arm.parameter_values)
    gamma = np.zeros(truth.size)
    gamma[10:20] = 5.0
    p = np.array([nominal[k] for k in model.parameter_names])
    kp, kv = np.full(n, 25.0), np.full(n, 10.0)
    P = [solve_continuous_lyapunov(np.array([[0.0, 1.0], [-a, -b]]).T, -np.eye(2)) for a, b in zip(kp, kv)]

    def reference(t):
        return np.sin(t) * np.array([1, 1]), np.cos(t) * np.array([1, 1]), -np.sin(t) * np.array([1, 1])

    def rhs(t, x):
        q, dq, theta = x[:n], x[n:2 * n], x[2 * n:]
        qr, dqr, ddqr = reference(t)
        tau = np.array(law(q, dq, qr, dqr, ddqr, theta, kp, kv, gamma, np.zeros(n), p)[0]).ravel()
        ddq = np.array(fd(q, dq, tau, plant_p)).ravel()
        rate = np.array(law(q, dq, qr, dqr, ddqr, theta, kp, kv, gamma, ddq, p)[1]).ravel()
        return np.concatenate([dq, ddq, rate])

    def terms(t, x) -> tuple[float, float, float]:
        """x^T P x, theta_tilde^T Gamma^-1 theta_tilde, |x|^2."""
        q, dq, theta = x[:n], x[n:2 * n], x[2 * n:]
        qr, dqr, _ = reference(t)
        errors = [np.array([a, b]) for a, b in zip(qr - q, dqr - dq)]
        tilde = (theta - truth)[gamma > 0]
        return (sum(xi @ Pi @ xi for xi, Pi in zip(errors, P)), tilde @ (tilde / gamma[gamma > 0]),
                sum(xi @ xi for xi in errors))

    x0 = np.concatenate([[0.3, -0.2], [0.0, 0.0], start])
    run = solve_ivp(rhs, (0, 6), x0, t_eval=np.linspace(0, 6, 1201), rtol=1e-10, atol=1e-12, method="DOP853")
    tracking, estimate, rate = np.array([terms(t, x) for t, x in zip(run.t, run.y.T)]).T
    V = tracking + estimate
    assert run.success and tracking[0] > 0.01
    assert np.max(np.diff(V)) < 1e-8 * V[0]
    integral = np.sum((rate[1:] + rate[:-1]) / 2 * np.diff(run.t))
    assert V[-1] - V[0] == pytest.approx(-integral, rel=1e-3)
    assert tracking[-1] < 0.05 * tracking[0]  # it did decrease: the test is not about a loop at rest
