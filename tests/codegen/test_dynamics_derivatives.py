"""The generated id_derivatives and fd_derivatives: against Pinocchio's analytical
derivatives on three URDF arms, every derived form against the others, and the form
emitted the smallest."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from conftest import PANDA, UR5, robot_data

from ctgen import spec
from ctgen.build import host
from ctgen.build.cache import cached_generation
from ctgen.codegen import dynamics_derivatives, functions, pipeline
from ctgen.common.verification import (
    EXACT_TOLERANCE,
    FD_TOLERANCE,
    central_difference,
    derivative_error,
    random_states,
    relative_error,
)
from ctgen.verify.validate import PINOCCHIO_TOLERANCE

#: Three arms of three makers, 6 and 7 joints (the xArm's 7 to its end effector).
URDF_ARMS = {"ur5": (UR5, None), "panda": (PANDA, "panda_hand"),
             "xarm7": ("xarm_description/urdf/xarm7.urdf", None)}


@pytest.mark.parametrize("arm", sorted(URDF_ARMS))
def test_the_generated_derivatives_agree_with_pinocchio(arm):
    """The C, compiled, at seeded states: dtau/dq, dtau/dv and M of computeRNEADerivatives,
    ddq/dq, ddq/dv and Minv of computeABADerivatives, to 1e-9 relative."""
    from ctgen.verify import pinocchio_reference

    path, tip = URDF_ARMS[arm]
    robot = pinocchio_reference.without_friction(spec.load(robot_data(path), selection=spec.ChainSelection(tip=tip)))
    reference = pinocchio_reference.reference_for(robot)
    folder, _ = cached_generation(robot)
    lib = host.load_library(folder, robot.name, ("id_derivatives", "fd_derivatives"))
    worst = {"id_derivatives": 0.0, "fd_derivatives": 0.0}
    for q, dq, ddq, tau in random_states(robot.nq, 30, seed=7):
        for quantity, inputs, expected in (("id_derivatives", ddq, reference.id_derivatives(q, dq, ddq)),
                                           ("fd_derivatives", tau, reference.fd_derivatives(q, dq, tau))):
            for value, ref in zip(lib[quantity](q, dq, inputs), expected):
                worst[quantity] = max(worst[quantity], relative_error(value, ref))
    assert max(worst.values()) < PINOCCHIO_TOLERANCE, worst
    assert min(worst.values()) > 0  # two implementations, not one number read twice


def _evaluate(expressions, model, inputs, values):
    """SX expressions of the model's q, dq and ``inputs`` evaluated at ``values``."""
    f = ca.Function("f", [model.q, model.dq, inputs], list(expressions))
    return [np.array(v) for v in f(*values)]


@pytest.mark.parametrize("robot", ["planar2", "puma560", "egeland3"])
def test_every_form_agrees_and_the_smallest_is_emitted(robot):
    """Reverse and forward AD of id and, on a Newton-Euler model (puma560), the analytical
    derivatives agree, the identity -M^-1 dtau/dx with each agrees with AD of fd itself, on
    a chain and on explicit dynamics (egeland3); and the emitted function has the fewest
    instructions of its forms."""
    model = pipeline.symbolic_model(spec.load(robot))
    n = model.nq
    rng = np.random.default_rng(3)
    q, dq, ddq, tau = rng.uniform(-1, 1, (4, n))
    ddq_sym, tau_sym = ca.SX.sym("a", n), ca.SX.sym("t", n)
    id_forms = {name: _evaluate(parts, model, ddq_sym, (q, dq, ddq))
                for name, parts in dynamics_derivatives.id_partials_candidates(model, ddq_sym).items()}
    fd = functions.forward_dynamics_function(model)
    partials = dynamics_derivatives.id_partials(model)
    fd_forms = {name: _evaluate(parts, model, tau_sym, (q, dq, tau))
                for name, parts in dynamics_derivatives.fd_partials_candidates(model, fd.function, tau_sym, partials).items()}
    analytical = model.formulation == "newton-euler" and not model.scaled
    assert analytical == (robot == "puma560")
    assert set(id_forms) == {"reverse", "forward"} | ({"analytical"} if analytical else set())
    assert len(fd_forms) == len(id_forms) + 1
    for forms in (id_forms, fd_forms):
        first, *rest = forms.values()
        for other in rest:
            for a, b in zip(first, other):
                assert relative_error(a, b) < EXACT_TOLERANCE
    emitted = {f.quantity: f.function.n_instructions() for f in pipeline.function_set(model)}
    for quantity, forms in (("id_derivatives", dynamics_derivatives.id_derivatives_forms(model, partials)),
                            ("fd_derivatives", dynamics_derivatives.fd_derivatives_forms(model, fd, partials))):
        assert emitted[quantity] == min(f.function.n_instructions() for f in forms.values())


def test_fd_derivatives_are_the_derivatives_of_fd():
    """Central differences of fd itself (no identity used) on the Puma 560, whose M has
    cond ~ 1e4 at some states: to FD_TOLERANCE relative to the larger of J and ddq."""
    model = pipeline.symbolic_model(spec.load("puma560"))
    fd = functions.forward_dynamics_function(model).function
    derivatives = dynamics_derivatives.fd_derivatives_function(model, functions.forward_dynamics_function(model),
                                                               dynamics_derivatives.id_partials(model))
    derivatives = derivatives.function
    rng = np.random.default_rng(5)
    for _ in range(5):
        q, dq, tau = rng.uniform(-1, 1, (3, model.nq))
        d_q, d_dq, minv = (np.array(v) for v in derivatives(q, dq, tau))
        ddq = np.array(fd(q, dq, tau)).ravel()
        assert derivative_error(d_q, central_difference(lambda x: np.array(fd(x, dq, tau)).ravel(), q), ddq) < FD_TOLERANCE
        assert derivative_error(d_dq, central_difference(lambda x: np.array(fd(q, x, tau)).ravel(), dq),
                                ddq) < FD_TOLERANCE
        assert derivative_error(minv, central_difference(lambda x: np.array(fd(q, dq, x)).ravel(), tau),
                                ddq) < FD_TOLERANCE


def test_symbolic_parameters_give_the_same_derivatives_at_the_nominal_values():
    numeric = pipeline.symbolic_model(spec.load("planar2"))
    symbolic = pipeline.symbolic_model(spec.load("planar2"), pipeline.GenerationOptions(symbolic_parameters=True))
    p = np.array(symbolic.parameter_nominal, float)
    q, dq, ddq = np.array([0.3, -0.7]), np.array([1.1, 0.4]), np.array([-2.0, 0.5])
    plain = dynamics_derivatives.id_derivatives_function(numeric, dynamics_derivatives.id_partials(numeric)).function(q, dq, ddq)
    with_p = dynamics_derivatives.id_derivatives_function(symbolic, dynamics_derivatives.id_partials(symbolic)).function(q, dq, ddq, p)
    for a, b in zip(plain, with_p):
        assert relative_error(np.array(a), np.array(b)) < EXACT_TOLERANCE
    heavier = p.copy()
    heavier[symbolic.parameter_names.index("m2")] *= 2
    changed = dynamics_derivatives.id_derivatives_function(symbolic, dynamics_derivatives.id_partials(symbolic)).function(q, dq, ddq, heavier)
    assert relative_error(np.array(changed[2]), np.array(plain[2])) > 0.1  # M follows p
