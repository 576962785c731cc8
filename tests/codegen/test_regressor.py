"""The parameter regressor: tau = Y theta against the generated id, against Pinocchio's
rnea and column for column against Pinocchio's computeJointTorqueRegressor; Y_b beta = Y theta.
The Slotine-Li regressor: Yr theta against Pinocchio's M ddqr + C dqr + g (crba,
computeCoriolisMatrix, computeGeneralizedGravity), Yr = Y at dqr = dq, and the generated
dM/dt - 2C skew-symmetric (M by the composite-rigid-body algorithm, C by Newton-Euler)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from conftest import PANDA, UR5, robot_data

from ctgen import spec
from ctgen.codegen import functions, pipeline, regressor
from ctgen.common.verification import EXACT_TOLERANCE, random_states, relative_error
from ctgen.dynamics.regressor import (
    BODY_FIELDS,
    body_inertial,
    standard_names,
    standard_parameters,
    standard_values,
)
from ctgen.verify import pinocchio_reference

ARMS = ("planar2", "puma560", "stanford", "panda", "ur5")
SAMPLES = 50


def _load(name: str):
    if name == "panda":
        return spec.load(robot_data(PANDA), selection=spec.ChainSelection(tip="panda_hand"))
    if name == "ur5":
        return spec.load(robot_data(UR5))
    return spec.load(name)


class _Arm:
    """One arm's symbolic model, its emitted regressor functions and Pinocchio's model."""

    def __init__(self, name: str):
        self.spec = _load(name)
        self.model = pipeline.symbolic_model(self.spec)
        built = {f.quantity: f.function for f in regressor.regressor_functions(self.model)}
        self.Y, self.Y_b = built["regressor"], built["regressor_base"]
        self.Yr, self.Yr_b = built["regressor_sl"], built["regressor_sl_base"]
        self.id = functions.inverse_dynamics_function(self.model).function
        self.theta = standard_values(self.model.chain, self.spec.parameter_values)
        self.base = regressor.model_base_parameters(self.model)
        self.pinocchio = pinocchio_reference.reference_for(pinocchio_reference.without_friction(self.spec))


@pytest.fixture(scope="module", params=ARMS)
def arm(request):
    return _Arm(request.param)


def test_regressor_times_the_nominal_parameters_is_inverse_dynamics(arm):
    for q, dq, ddq, _ in random_states(arm.spec.nq, SAMPLES, seed=3):
        Y = np.array(arm.Y(q, dq, ddq))
        tau = np.array(arm.id(q, dq, ddq)).ravel()
        assert relative_error(Y @ arm.theta, tau, scale=np.abs(Y * arm.theta).max()) < EXACT_TOLERANCE


def test_regressor_times_the_nominal_parameters_is_pinocchios_rnea_plus_friction(arm):
    """Pinocchio ignores joint friction; the spec's viscous and Coulomb terms are added here."""
    n = arm.spec.nq
    viscous = arm.theta[10 * n::3]
    coulomb = arm.theta[10 * n + 1::3]
    for q, dq, ddq, _ in random_states(n, SAMPLES, seed=4):
        tau = arm.pinocchio.id(q, dq, ddq) + viscous * dq + coulomb * np.sign(dq)
        Y = np.array(arm.Y(q, dq, ddq))
        assert relative_error(Y @ arm.theta, tau, scale=np.abs(Y * arm.theta).max()) < EXACT_TOLERANCE


def test_regressor_equals_pinocchios_column_for_column(arm):
    """The body columns are Pinocchio's computeJointTorqueRegressor (same order, same frame)."""
    pin, model, data = arm.pinocchio.pin, arm.pinocchio.model, arm.pinocchio.data
    n = arm.spec.nq
    for q, dq, ddq, _ in random_states(n, SAMPLES, seed=5):
        reference = pin.computeJointTorqueRegressor(model, data, arm.pinocchio.config(q), dq, ddq)
        Y = np.array(arm.Y(q, dq, ddq))
        assert relative_error(Y[:, :10 * n], reference) < EXACT_TOLERANCE


def test_joint_columns_are_viscous_coulomb_armature(arm):
    n = arm.spec.nq
    for q, dq, ddq, _ in random_states(n, 5, seed=6):
        joint = np.array(arm.Y(q, dq, ddq))[:, 10 * n:]
        assert np.array_equal(joint[:, 0::3], np.diag(dq))
        assert np.array_equal(joint[:, 1::3], np.diag(np.sign(dq)))
        assert np.array_equal(joint[:, 2::3], np.diag(ddq))


def test_base_regressor_times_beta_is_regressor_times_theta(arm):
    """For any theta, not only the nominal one: Y_b (P theta) = Y theta."""
    rng = np.random.default_rng(7)
    P = arm.base.projection(arm.spec.parameter_values)
    for q, dq, ddq, _ in random_states(arm.spec.nq, SAMPLES, seed=8):
        theta = rng.normal(size=arm.theta.size)
        Y = np.array(arm.Y(q, dq, ddq))
        Y_b = np.array(arm.Y_b(q, dq, ddq))
        assert relative_error(Y_b @ (P @ theta), Y @ theta, scale=np.abs(Y * theta).max()) < EXACT_TOLERANCE


def _friction(arm, dq) -> np.ndarray:
    """The spec's viscous and Coulomb torques at dq (Pinocchio has no joint friction)."""
    n = arm.spec.nq
    return arm.theta[10 * n::3] * dq + arm.theta[10 * n + 1::3] * np.sign(dq)


def test_slotine_li_regressor_is_pinocchios_m_ddqr_c_dqr_g(arm):
    """Yr theta = M ddqr + C(q, dq) dqr + g + F(dq), each term Pinocchio's (its C the
    Christoffel matrix), at states where dqr and ddqr are not dq and ddq."""
    rng = np.random.default_rng(11)
    ref = arm.pinocchio
    for q, dq, ddqr, _ in random_states(arm.spec.nq, SAMPLES, seed=12):
        dqr = rng.normal(size=arm.spec.nq)
        Yr = np.array(arm.Yr(q, dq, dqr, ddqr))
        expected = ref.M(q) @ ddqr + ref.C(q, dq) @ dqr + ref.G(q) + _friction(arm, dq)
        assert relative_error(Yr @ arm.theta, expected, scale=np.abs(Yr * arm.theta).max()) < EXACT_TOLERANCE


def test_slotine_li_regressor_at_the_measured_velocity_is_the_regressor(arm):
    """dqr = dq: C dq is the velocity term, so Yr(q, dq, dq, a) = Y(q, dq, a), column for column."""
    for q, dq, ddq, _ in random_states(arm.spec.nq, 10, seed=13):
        Y = np.array(arm.Y(q, dq, ddq))
        assert relative_error(np.array(arm.Yr(q, dq, dq, ddq)), Y) < EXACT_TOLERANCE


def test_base_slotine_li_regressor_is_its_base_columns(arm):
    """Yr_b is Yr's columns of the base parameters, so Yr_b (P theta) = Yr theta for any theta."""
    rng = np.random.default_rng(14)
    P = arm.base.projection(arm.spec.parameter_values)
    for q, dq, ddqr, dqr in random_states(arm.spec.nq, 10, seed=15):
        theta = rng.normal(size=arm.theta.size)
        Yr = np.array(arm.Yr(q, dq, dqr, ddqr))
        Yr_b = np.array(arm.Yr_b(q, dq, dqr, ddqr))
        assert np.array_equal(Yr_b, Yr[:, list(arm.base.independent)])
        assert relative_error(Yr_b @ (P @ theta), Yr @ theta, scale=np.abs(Yr * theta).max()) < EXACT_TOLERANCE


def test_dm_dt_minus_2c_is_skew_symmetric(arm):
    """x^T (dM/dt - 2C) x = 0: the generated M (composite rigid bodies) differentiated along
    dq, against the generated C (Newton-Euler's 1/2 dV/d(dq)), two independent routes."""
    model = arm.model
    dM = ca.reshape(ca.jtimes(ca.vec(model.M), model.q, model.dq), model.nq, model.nq)
    skew = ca.Function("skew", [model.q, model.dq], [dM - 2 * model.C, ca.fabs(dM) + 2 * ca.fabs(model.C)])
    for q, dq, _, _ in random_states(arm.spec.nq, SAMPLES, seed=16):
        A, size = (np.array(x) for x in skew(q, dq))
        assert np.abs(A + A.T).max() < EXACT_TOLERANCE * max(size.max(), 1.0), np.abs(A + A.T).max()
    assert np.abs(np.array(skew(np.full(arm.spec.nq, 0.3), np.full(arm.spec.nq, 0.7))[0])).max() > 1e-3


def test_standard_parameters_round_trip_to_mass_com_and_inertia():
    """body_inertial inverts the parallel-axis step of standard_parameters (puma560's link 2
    has an offset centre of mass and a rotated frame)."""
    puma = spec.load("puma560")
    model = pipeline.symbolic_model(puma)
    theta = standard_values(model.chain, puma.parameter_values)
    mass, com, inertia = body_inertial(theta, 1)
    joint = model.chain.joints[1]
    link = model.chain.links[1]
    r, p = np.array(joint.after[:3, :3], float), np.array(joint.after[:3, 3], float).ravel()
    assert mass == pytest.approx(float(link.mass))
    assert np.allclose(com, r @ np.array(link.com, float).ravel() + p, atol=1e-15)
    assert np.allclose(inertia, r @ np.array(link.inertia, float) @ r.T, atol=1e-15)
    assert len(standard_parameters(model.chain)) == len(standard_names(puma.nq)) == 13 * puma.nq


def test_header_names_every_column(planar2_dir):
    header = (planar2_dir / "planar2.h").read_text()
    block = header.split("planar2_regressor: ")[1].split("*/")[0]
    for k, name in enumerate(standard_names(2)):
        assert f" {k:>3}  {name}: " in block
    base = header.split("planar2_regressor_base: ")[1].split("*/")[0]
    assert "Izz1R = Ia1 + Izz1 + a1^2 m2" in base


def test_compiled_regressor_agrees_with_its_casadi_function(planar2_dir):
    from ctgen.build import host

    lib = host.load_library(planar2_dir, "planar2", ("regressor", "regressor_base", "regressor_sl",
                                                      "regressor_sl_base"))
    arm = _Arm("planar2")
    for q, dq, ddq, dqr in random_states(2, 20, seed=9):
        assert relative_error(lib["regressor"](q, dq, ddq)[0], np.array(arm.Y(q, dq, ddq))) < EXACT_TOLERANCE
        assert relative_error(lib["regressor_base"](q, dq, ddq)[0], np.array(arm.Y_b(q, dq, ddq))) < EXACT_TOLERANCE
        assert relative_error(lib["regressor_sl"](q, dq, dqr, ddq)[0],
                              np.array(arm.Yr(q, dq, dqr, ddq))) < EXACT_TOLERANCE
        assert relative_error(lib["regressor_sl_base"](q, dq, dqr, ddq)[0],
                              np.array(arm.Yr_b(q, dq, dqr, ddq))) < EXACT_TOLERANCE


def test_explicit_dynamics_have_no_regressor():
    model = pipeline.symbolic_model(spec.load("egeland3"))
    assert regressor.regressor_functions(model) == []
    assert "regressor" not in [f.quantity for f in pipeline.function_set(model)]


def test_body_fields_are_pinocchios_order():
    """Pinocchio's Inertia.toDynamicParameters: m, m c, then I about the origin as
    xx, xy, yy, xz, yz, zz."""
    pin = pytest.importorskip("pinocchio")
    inertia = pin.Inertia(2.0, np.array([0.1, 0.2, 0.3]), np.diag([1.0, 2.0, 3.0]))
    values = inertia.toDynamicParameters()
    origin = inertia.inertia + 2.0 * (0.14 * np.eye(3) - np.outer([0.1, 0.2, 0.3], [0.1, 0.2, 0.3]))
    expected = dict(zip(BODY_FIELDS, values))
    assert expected["m"] == 2.0 and expected["mz"] == pytest.approx(0.6)
    assert expected["Ixy"] == pytest.approx(origin[0, 1]) and expected["Iyy"] == pytest.approx(origin[1, 1])
    assert expected["Ixz"] == pytest.approx(origin[0, 2]) and expected["Izz"] == pytest.approx(origin[2, 2])
