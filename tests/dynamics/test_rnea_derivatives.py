"""dynamics.rnea_derivatives: the analytical derivatives of RNEA (Carpentier and Mansard
2018) against CasADi's AD of the lowered inverse dynamics and against Pinocchio's
computeRNEADerivatives; and the form is a candidate of id_derivatives only where it applies."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from conftest import arm_spec
from specs import SPATIAL_ARM

from ctgen import spec
from ctgen.codegen import dynamics_derivatives, pipeline
from ctgen.common.verification import EXACT_TOLERANCE, random_states, relative_error
from ctgen.dynamics import rnea_derivatives
from ctgen.spec.payload import Payload, attach
from ctgen.verify import pinocchio_reference
from ctgen.verify.validate import PINOCCHIO_TOLERANCE

NEWTON_EULER = pipeline.GenerationOptions(formulation="newton-euler")


def _spec(robot: str):
    """A built-in arm, a URDF arm (friction read from its URDF), the spatial arm with a
    prismatic joint and every kind of joint friction, or the UR5 with a payload."""
    if robot == "spatial3":
        return spec.parse(SPATIAL_ARM, "spatial3.toml")
    if robot == "ur5+payload":
        ur5 = arm_spec("ur5")
        return attach(ur5, Payload(2.0, (0.01, 0.02, 0.05), (0.01, 0.02, 0.03, 0.001, 0.0, 0.0)), ur5.source,
                      "--payload")
    return arm_spec(robot)


def _analytical_and_ad(model):
    """f(q, dq, ddq) -> (analytical dtau/dq, dtau/d(dq), AD dtau/dq, dtau/d(dq))."""
    ddq = ca.SX.sym("ddq", model.nq)
    dq_part, dv_part = dynamics_derivatives.id_partials_candidates(model, ddq)["analytical"]
    tau = model.inverse_dynamics(ddq)
    inputs = [model.q, model.dq, ddq] + ([model.p] if model.p is not None else [])
    return ca.Function("f", inputs, [dq_part, dv_part, ca.jacobian(tau, model.q), ca.jacobian(tau, model.dq)])


@pytest.mark.parametrize("robot", ["planar2", "puma560", "stanford", "ur5", "panda", "spatial3", "ur5+payload"])
def test_the_analytical_derivatives_are_those_of_newton_euler(robot):
    """Against ca.jacobian of the model's own inverse dynamics (regrouped parameters,
    gravity, viscous and Coulomb friction, armature) to 1e-12 relative."""
    model = pipeline.symbolic_model(_spec(robot), NEWTON_EULER)
    f = _analytical_and_ad(model)
    for q, dq, ddq, _ in random_states(model.nq, 5, seed=11):
        d_q, d_v, ad_q, ad_v = (np.array(v) for v in f(q, dq, ddq))
        assert relative_error(d_q, ad_q) < EXACT_TOLERANCE
        assert relative_error(d_v, ad_v) < EXACT_TOLERANCE


def test_with_the_parameters_as_inputs():
    """With p, the chain's own parameters (no regrouping) lowered as entries of p."""
    model = pipeline.symbolic_model(spec.parse(SPATIAL_ARM, "spatial3.toml"),
                                    pipeline.GenerationOptions(formulation="newton-euler", symbolic_parameters=True))
    f = _analytical_and_ad(model)
    p = np.array(model.parameter_nominal, float) * 1.3
    for q, dq, ddq, _ in random_states(model.nq, 3, seed=12):
        d_q, d_v, ad_q, ad_v = (np.array(v) for v in f(q, dq, ddq, p))
        assert relative_error(d_q, ad_q) < EXACT_TOLERANCE
        assert relative_error(d_v, ad_v) < EXACT_TOLERANCE


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_against_pinocchio(robot):
    """computeRNEADerivatives' dtau/dq and dtau/dv to 1e-9 relative (Pinocchio has no friction)."""
    s = pinocchio_reference.without_friction(arm_spec(robot))
    reference = pinocchio_reference.reference_for(s)
    model = pipeline.symbolic_model(s, NEWTON_EULER)
    ddq = ca.SX.sym("ddq", model.nq)
    f = ca.Function("f", [model.q, model.dq, ddq],
                    list(rnea_derivatives.rnea_derivatives(model.chain, model.algebra, model.q, model.dq, ddq)))
    for q, dq, ddq_value, _ in random_states(model.nq, 10, seed=13):
        for value, expected in zip(f(q, dq, ddq_value), reference.id_derivatives(q, dq, ddq_value)):
            assert relative_error(np.array(value), expected) < PINOCCHIO_TOLERANCE


def test_every_meeting_depth_gives_the_same_derivatives():
    """The upper triangle met in the row's frame, the column's or between: one answer."""
    model = pipeline.symbolic_model(arm_spec("panda"), NEWTON_EULER)
    n, ddq = model.nq, ca.SX.sym("ddq", model.nq)
    values = []
    q, dq, ddq_value, _ = next(random_states(n, 1, seed=14))
    for depths in (list(range(n)), [n - 1] * n, [2, 2, 4, 4, 5, 6, 6]):
        parts = rnea_derivatives.partial_derivatives(model.chain, model.algebra, model.q, model.dq, ddq, depths=depths)
        values.append([np.array(v) for v in ca.Function("f", [model.q, model.dq, ddq], list(parts))(q, dq, ddq_value)])
    for other in values[1:]:
        for a, b in zip(values[0], other):
            assert relative_error(a, b) < EXACT_TOLERANCE


def test_a_candidate_only_of_unscaled_newton_euler_models():
    """Lagrange's and model-error models keep AD; the Panda's emitted form is the analytical
    one, about half the instructions of reverse AD."""
    ddq = ca.SX.sym("ddq", 2)
    planar2 = spec.load("planar2")
    lagrange = pipeline.symbolic_model(planar2, pipeline.GenerationOptions(formulation="lagrange"))
    scaled = pipeline.symbolic_model(planar2, pipeline.GenerationOptions(formulation="newton-euler", model_error=True))
    for model in (lagrange, scaled):
        assert set(dynamics_derivatives.id_partials_candidates(model, ddq)) == {"reverse", "forward"}
    panda = pipeline.symbolic_model(arm_spec("panda"), NEWTON_EULER)
    partials = dynamics_derivatives.id_partials(panda)
    forms = dynamics_derivatives.id_derivatives_forms(panda, partials)
    sizes = {name: f.function.n_instructions() for name, f in forms.items()}
    assert sizes["analytical"] < sizes["reverse"] / 1.5, sizes
    emitted = dynamics_derivatives.id_derivatives_function(panda, partials)
    assert emitted.function.n_instructions() == sizes["analytical"]
    assert "Carpentier and Mansard" in emitted.doc
